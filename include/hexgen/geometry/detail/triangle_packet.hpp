// hexgen/geometry/detail/triangle_packet.hpp
// TriPacket4: up to four triangles in float structure-of-arrays layout, the cheap first test of the
// closest-point search before the exact double evaluation (closest_point_triangle.hpp).
//
// A packet holds, per lane k < lanes, the triangle of BVH leaf position first + k:
//   a           first corner
//   ab, ac      edges b - a, c - a
//   iab,iac,ibc 1 / squared length of ab, ac, bc (the segment parameters need no division)
//   g1, g2      in-plane barycentric gradients: for a point q of the plane, q - a = u ab + v ac with
//               u = g1.(q - a), v = g2.(q - a) (so g1.ab = 1, g1.ac = 0, g2.ab = 0, g2.ac = 1, both normal to n)
//   n           unit normal
// all computed in double, then rounded to float. distance2() returns the float squared distances of one point to
// the four triangles, branch free: the plane distance when (u, v) is inside the triangle, else the nearest of the
// three edges (segments). Unused lanes repeat lane 0. Without SSE it returns only the squared plane distance
// (a lower bound; measured faster there than the full float distance).
//
// Accuracy (what the caller's margin must cover): rounding the data and the query to float moves the triangle
// and the point by a few 1e-8 of the largest coordinate magnitude M (|corners|, |query|); the float arithmetic
// errs by a few 1e-7 M: an edge parameter off by dt gives a distance too large by at most dt |e| ~ ulp |p - a|,
// and a point classified on the wrong side of an edge is within ~ulp |p - a| of it (the wrong formula then
// differs from the right one by that much: the plane distance is never larger than the true distance). So the
// float distance exceeds the exact one by less than ~2e-6 M; SurfaceIndex prunes a triangle only when its float
// distance is larger than the bound plus 1e-5 M (plus a relative 1e-5), and evaluates every other one exactly.
// A triangle whose float data is not finite (coordinates beyond float range, or a sliver so thin that a
// gradient overflows) is stored as a "pass" lane: all zero, which gives distance 0, so it is always evaluated
// exactly.
#pragma once
#include <cmath>
#include <cstdint>
#if defined(__SSE2__) || defined(_M_X64)
#include <immintrin.h>
#define HEXGEN_PACKET_SSE 1
#endif

#include "../../core/config.hpp"
#include "../../core/types.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail {

struct alignas(16) TriPacket4 {
    float a[3][4];
    float ab[3][4];
    float ac[3][4];
    float g1[3][4];
    float g2[3][4];
    float n[3][4];
    float iab[4], iac[4], ibc[4];
    std::int32_t first = 0;  ///< BVH leaf position of lane 0
    std::int32_t lanes = 0;  ///< triangles in the packet (1..4); lanes >= this repeat lane 0
    std::int32_t pad_[2] = {0, 0};

    /// Stores triangle (a, b, c) in lane k (all-zero "pass" lane when its float data is not finite).
    void set(int k, const Point& pa, const Point& pb, const Point& pc) {
        const Vec3 e1 = pb - pa, e2 = pc - pa, e3 = pc - pb;
        const Vec3 nn = e1.cross(e2);
        const double n2 = nn.squaredNorm();
        // g1 = (e2 x n) / (e1 . (e2 x n)), g2 = (n x e1) / (e2 . (n x e1)); e1 . (e2 x n) = |n|^2
        const Vec3 g1v = e2.cross(nn) / n2, g2v = nn.cross(e1) / n2;
        const Vec3 nu = nn / std::sqrt(n2);
        const double i1 = 1.0 / e1.squaredNorm(), i2 = 1.0 / e2.squaredNorm(), i3 = 1.0 / e3.squaredNorm();
        float v[21];
        for (int d = 0; d < 3; ++d) {
            v[d] = static_cast<float>(pa[d]);
            v[3 + d] = static_cast<float>(e1[d]);
            v[6 + d] = static_cast<float>(e2[d]);
            v[9 + d] = static_cast<float>(g1v[d]);
            v[12 + d] = static_cast<float>(g2v[d]);
            v[15 + d] = static_cast<float>(nu[d]);
        }
        v[18] = static_cast<float>(i1);
        v[19] = static_cast<float>(i2);
        v[20] = static_cast<float>(i3);
        bool finite = n2 > 0;
        for (const float x : v) finite = finite && std::isfinite(x);
        // the products of the filter stay finite too (|p - a| |g| and |e|^2 / |e|^2 well inside float range)
        for (int d = 0; d < 21 && finite; ++d) finite = std::abs(v[d]) < 1e18f;
        if (!finite)
            for (float& x : v) x = 0.0f;
        for (int d = 0; d < 3; ++d) {
            a[d][k] = v[d];
            ab[d][k] = v[3 + d];
            ac[d][k] = v[6 + d];
            g1[d][k] = v[9 + d];
            g2[d][k] = v[12 + d];
            n[d][k] = v[15 + d];
        }
        iab[k] = v[18];
        iac[k] = v[19];
        ibc[k] = v[20];
    }
    /// Copies lane 0 into lanes [from, 4).
    void fill_from_lane0(int from) {
        for (int k = from; k < 4; ++k) {
            for (int d = 0; d < 3; ++d) {
                a[d][k] = a[d][0];
                ab[d][k] = ab[d][0];
                ac[d][k] = ac[d][0];
                g1[d][k] = g1[d][0];
                g2[d][k] = g2[d][0];
                n[d][k] = n[d][0];
            }
            iab[k] = iab[0];
            iac[k] = iac[0];
            ibc[k] = ibc[0];
        }
    }

    /// Float squared distances from (px, py, pz) to the four lanes into d2; returns the mask of the used lanes
    /// (k < lanes) with d2 <= thr. Without SSE, d2 is only the squared plane distance (a lower bound).
    int distance2(float px, float py, float pz, float thr, float* d2) const {
#ifdef HEXGEN_PACKET_SSE
        const __m128 zero = _mm_setzero_ps(), one = _mm_set1_ps(1.0f);
        const __m128 apx = _mm_sub_ps(_mm_set1_ps(px), _mm_load_ps(a[0]));
        const __m128 apy = _mm_sub_ps(_mm_set1_ps(py), _mm_load_ps(a[1]));
        const __m128 apz = _mm_sub_ps(_mm_set1_ps(pz), _mm_load_ps(a[2]));
        auto dot = [](__m128 x0, __m128 y0, __m128 z0, __m128 x1, __m128 y1, __m128 z1) {
            return _mm_add_ps(_mm_add_ps(_mm_mul_ps(x0, x1), _mm_mul_ps(y0, y1)), _mm_mul_ps(z0, z1));
        };
        // squared distance from v to the segment [0, e] (inverse squared length ie)
        auto segment = [&](__m128 vx, __m128 vy, __m128 vz, __m128 ex, __m128 ey, __m128 ez, __m128 ie) {
            const __m128 t = _mm_min_ps(_mm_max_ps(_mm_mul_ps(dot(vx, vy, vz, ex, ey, ez), ie), zero), one);
            const __m128 rx = _mm_sub_ps(vx, _mm_mul_ps(t, ex));
            const __m128 ry = _mm_sub_ps(vy, _mm_mul_ps(t, ey));
            const __m128 rz = _mm_sub_ps(vz, _mm_mul_ps(t, ez));
            return dot(rx, ry, rz, rx, ry, rz);
        };
        const __m128 abx = _mm_load_ps(ab[0]), aby = _mm_load_ps(ab[1]), abz = _mm_load_ps(ab[2]);
        const __m128 acx = _mm_load_ps(ac[0]), acy = _mm_load_ps(ac[1]), acz = _mm_load_ps(ac[2]);
        const __m128 dab = segment(apx, apy, apz, abx, aby, abz, _mm_load_ps(iab));
        const __m128 dac = segment(apx, apy, apz, acx, acy, acz, _mm_load_ps(iac));
        const __m128 dbc = segment(_mm_sub_ps(apx, abx), _mm_sub_ps(apy, aby), _mm_sub_ps(apz, abz), _mm_sub_ps(acx, abx),
                                   _mm_sub_ps(acy, aby), _mm_sub_ps(acz, abz), _mm_load_ps(ibc));
        const __m128 u = dot(apx, apy, apz, _mm_load_ps(g1[0]), _mm_load_ps(g1[1]), _mm_load_ps(g1[2]));
        const __m128 v = dot(apx, apy, apz, _mm_load_ps(g2[0]), _mm_load_ps(g2[1]), _mm_load_ps(g2[2]));
        const __m128 h = dot(apx, apy, apz, _mm_load_ps(n[0]), _mm_load_ps(n[1]), _mm_load_ps(n[2]));
        const __m128 inside = _mm_and_ps(_mm_and_ps(_mm_cmpge_ps(u, zero), _mm_cmpge_ps(v, zero)),
                                         _mm_cmple_ps(_mm_add_ps(u, v), one));
        const __m128 edge = _mm_min_ps(_mm_min_ps(dab, dac), dbc);
        const __m128 d = _mm_or_ps(_mm_and_ps(inside, _mm_mul_ps(h, h)), _mm_andnot_ps(inside, edge));
        _mm_storeu_ps(d2, d);
        return _mm_movemask_ps(_mm_cmple_ps(d, _mm_set1_ps(thr))) & ((1 << lanes) - 1);
#else
        // without SSE the full float distance costs more than it saves: the plane distance, a lower bound of
        // the distance, is the test (the exact evaluation does the rest)
        int mask = 0;
        for (int k = 0; k < 4; ++k) {
            const float h = (px - a[0][k]) * n[0][k] + (py - a[1][k]) * n[1][k] + (pz - a[2][k]) * n[2][k];
            d2[k] = h * h;
            if (k < lanes && d2[k] <= thr) mask |= 1 << k;
        }
        return mask;
#endif
    }
};
static_assert(sizeof(TriPacket4) % 16 == 0, "packets keep 16-byte alignment in arrays");

}  // namespace detail
HEXGEN_NAMESPACE_END
