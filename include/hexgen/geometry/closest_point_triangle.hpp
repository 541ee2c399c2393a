// hexgen/geometry/closest_point_triangle.hpp
// Exact closest point of a point to one triangle (and to one segment).
//
// closest_point_on_triangle(p, a, b, c) classifies p into the seven Voronoi regions of the triangle
// (interior, three edges, three vertices) and returns the closest point, its barycentric coordinates
// (weights of a, b, c, summing to 1), which feature it lies on, and the distance. The triangle id of the
// result is invalid_index (the caller fills it in). Degenerate triangles (zero area, see
// is_degenerate_triangle) are handled without division by zero: the closest point over the three edges.
//
// closest_point_on_segment(p, a, b) returns the parameter t in [0,1] of the closest point a + t (b - a)
// (0 for a zero-length segment).
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "../core/types.hpp"

HEXGEN_NAMESPACE_BEGIN

/// Which feature of a triangle (a, b, c) = (tri[0], tri[1], tri[2]) a closest point lies on.
/// Edge k is (tri[k], tri[(k+1)%3]); Vertex k is tri[k].
enum class ClosestFeature : std::uint8_t { Face, Edge0, Edge1, Edge2, Vertex0, Vertex1, Vertex2 };

/// Result of a closest-point query on a triangle or a surface.
struct ClosestPoint {
    Point point = Point::Zero();                          ///< the closest point
    Index triangle = invalid_index;                       ///< triangle id (invalid_index: none found)
    Eigen::Vector3d barycentric = Eigen::Vector3d::Zero(); ///< weights of tri[0], tri[1], tri[2]
    ClosestFeature feature = ClosestFeature::Face;        ///< feature of the triangle it lies on
    double distance = std::numeric_limits<double>::infinity(); ///< |p - point|
};

/// True when triangle (a, b, c) has (numerically) zero area: |ab x ac| <= 1e-14 |ab| |ac| (or a zero edge).
inline bool is_degenerate_triangle(const Point& a, const Point& b, const Point& c) {
    const Vec3 ab = b - a, ac = c - a;
    const double n2 = ab.cross(ac).squaredNorm();
    const double l2 = ab.squaredNorm() * ac.squaredNorm();
    return !(n2 > 1e-28 * l2) || !(n2 > 0.0);
}

/// Parameter t in [0,1] of the closest point a + t (b - a) of segment ab to p.
inline double closest_point_on_segment(const Point& p, const Point& a, const Point& b) {
    const Vec3 ab = b - a;
    const double l2 = ab.squaredNorm();
    if (!(l2 > 0.0)) return 0.0;
    return std::clamp((p - a).dot(ab) / l2, 0.0, 1.0);
}

namespace detail {
inline ClosestPoint make_closest(const Point& p, const Point& q, double wa, double wb, double wc, ClosestFeature f) {
    ClosestPoint r;
    r.point = q;
    r.barycentric = Eigen::Vector3d(wa, wb, wc);
    r.feature = f;
    r.distance = (p - q).norm();
    return r;
}

/// Closest point over the three edges (used for degenerate triangles).
inline ClosestPoint closest_point_on_triangle_edges(const Point& p, const Point& a, const Point& b, const Point& c) {
    const Point* v[3] = {&a, &b, &c};
    ClosestPoint best;
    for (int k = 0; k < 3; ++k) {
        const Point& s = *v[k];
        const Point& e = *v[(k + 1) % 3];
        const double t = closest_point_on_segment(p, s, e);
        const Point q = s + t * (e - s);
        const double d = (p - q).norm();
        if (d < best.distance) {
            double w[3] = {0, 0, 0};
            w[k] = 1.0 - t;
            w[(k + 1) % 3] = t;
            ClosestFeature f = static_cast<ClosestFeature>(static_cast<int>(ClosestFeature::Edge0) + k);
            if (t <= 0.0) f = static_cast<ClosestFeature>(static_cast<int>(ClosestFeature::Vertex0) + k);
            if (t >= 1.0) f = static_cast<ClosestFeature>(static_cast<int>(ClosestFeature::Vertex0) + (k + 1) % 3);
            best = make_closest(p, q, w[0], w[1], w[2], f);
        }
    }
    return best;
}
}  // namespace detail

/// Exact closest point of p on triangle (a, b, c), by Voronoi region (after Ericson, Real-Time Collision
/// Detection, 5.1.5). The returned triangle id is invalid_index.
inline ClosestPoint closest_point_on_triangle(const Point& p, const Point& a, const Point& b, const Point& c) {
    using detail::make_closest;
    const Vec3 ab = b - a, ac = c - a, ap = p - a;
    const double d1 = ab.dot(ap), d2 = ac.dot(ap);
    if (d1 <= 0.0 && d2 <= 0.0) return make_closest(p, a, 1, 0, 0, ClosestFeature::Vertex0);
    const Vec3 bp = p - b;
    const double d3 = ab.dot(bp), d4 = ac.dot(bp);
    if (d3 >= 0.0 && d4 <= d3) return make_closest(p, b, 0, 1, 0, ClosestFeature::Vertex1);
    const Vec3 cp = p - c;
    const double d5 = ab.dot(cp), d6 = ac.dot(cp);
    if (d6 >= 0.0 && d5 <= d6) return make_closest(p, c, 0, 0, 1, ClosestFeature::Vertex2);
    if (is_degenerate_triangle(a, b, c)) return detail::closest_point_on_triangle_edges(p, a, b, c);
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
        const double den = d1 - d3;
        const double v = den > 0.0 ? std::min(1.0, d1 / den) : 0.0;
        return make_closest(p, a + v * ab, 1 - v, v, 0, ClosestFeature::Edge0);
    }
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
        const double den = d2 - d6;
        const double w = den > 0.0 ? std::min(1.0, d2 / den) : 0.0;
        return make_closest(p, a + w * ac, 1 - w, 0, w, ClosestFeature::Edge2);
    }
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
        const double den = (d4 - d3) + (d5 - d6);
        const double w = den > 0.0 ? std::min(1.0, (d4 - d3) / den) : 0.0;
        return make_closest(p, b + w * (c - b), 0, 1 - w, w, ClosestFeature::Edge1);
    }
    const double denom = va + vb + vc;
    if (!(denom > 0.0)) return detail::closest_point_on_triangle_edges(p, a, b, c);
    const double v = vb / denom, w = vc / denom;
    return make_closest(p, a + v * ab + w * ac, 1 - v - w, v, w, ClosestFeature::Face);
}

namespace detail {
/// Squared distance from p to a non-degenerate triangle (a, b, c): the same regions as
/// closest_point_on_triangle without building the result (the inner loop of the surface queries).
inline double triangle_distance2(const Point& p, const Point& a, const Point& b, const Point& c) {
    const Vec3 ab = b - a, ac = c - a, ap = p - a;
    const double d1 = ab.dot(ap), d2 = ac.dot(ap);
    if (d1 <= 0.0 && d2 <= 0.0) return ap.squaredNorm();
    const Vec3 bp = p - b;
    const double d3 = ab.dot(bp), d4 = ac.dot(bp);
    if (d3 >= 0.0 && d4 <= d3) return bp.squaredNorm();
    const Vec3 cp = p - c;
    const double d5 = ab.dot(cp), d6 = ac.dot(cp);
    if (d6 >= 0.0 && d5 <= d6) return cp.squaredNorm();
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
        const double den = d1 - d3;
        const double v = den > 0.0 ? std::min(1.0, d1 / den) : 0.0;
        return (ap - v * ab).squaredNorm();
    }
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
        const double den = d2 - d6;
        const double w = den > 0.0 ? std::min(1.0, d2 / den) : 0.0;
        return (ap - w * ac).squaredNorm();
    }
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
        const double den = (d4 - d3) + (d5 - d6);
        const double w = den > 0.0 ? std::min(1.0, (d4 - d3) / den) : 0.0;
        return (bp - w * (c - b)).squaredNorm();
    }
    const double denom = va + vb + vc;
    if (!(denom > 0.0)) {
        const double d = closest_point_on_triangle_edges(p, a, b, c).distance;
        return d * d;
    }
    const double v = vb / denom, w = vc / denom;
    return (ap - v * ab - w * ac).squaredNorm();
}
}  // namespace detail

HEXGEN_NAMESPACE_END
