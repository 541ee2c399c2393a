// hexgen/geometry/detail/fast_winding.hpp
// Hierarchical ("fast") generalised winding number over a TriangleBvh (after Barill, Dickson, Schmidt,
// Levin, Jacobson 2018, "Fast winding numbers for soups and clouds").
//
// Per BVH node, with a_t n_t = (b - a) x (c - a) / 2 the area-weighted normal and c_t the centroid of each
// triangle t below it:
//   area    A = sum |a_t n_t|
//   centre  p = sum |a_t n_t| c_t / A
//   normal  N = sum a_t n_t                                (order-1, dipole term)
//   C       C_ij = sum (a_t n_t)_i (c_t - p)_j            (order-2 term, exact for the linear part)
//   radius  r >= max |x - p| over the node's triangles
// The solid angle seen from q of the node's triangles is, for r = p - q far away (|r| > beta * radius),
//   Omega ~ N.r/|r|^3 + tr(C)/|r|^3 - 3 r^T C r/|r|^5     (Taylor expansion of x -> (x-q)/|x-q|^3 at p),
// otherwise the children are visited and leaves are summed exactly (Van Oosterom-Strackee). Winding = Omega/4pi.
#pragma once
#include <cmath>
#include <vector>

#include "solid_angle.hpp"
#include "triangle_bvh.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail {

struct WindingNode {
    Point center;     ///< p
    double radius2;   ///< radius^2
    Vec3 normal;      ///< N
    double area;      ///< A
    double sym[6];    ///< symmetric part of C: xx, yy, zz, xy, xz, yz (only it enters the expansion)
};

/// Node moments, bottom up (children have larger indices than parents).
inline std::vector<WindingNode> build_winding_nodes(const TriangleBvh& bvh, int threads = 1) {
    const std::size_t nn = bvh.nodes.size();
    std::vector<WindingNode> w(nn);
    std::vector<Eigen::Matrix3d> second(nn);
    std::vector<double> radius(nn);
    auto node = [&](std::size_t i) {
        const BvhNode& nd = bvh.nodes[i];
        WindingNode& o = w[i];
        Eigen::Matrix3d& C = second[i];
        o.normal.setZero();
        C.setZero();
        o.area = 0;
        double r = 0;
        if (nd.leaf()) {
            Point acc = Point::Zero();
            Vec3 an[8];
            Point cen[8];
            HEXGEN_ASSERT(nd.count <= 8, "BVH leaves hold at most 8 triangles");
            for (std::int32_t j = 0; j < nd.count; ++j) {
                const auto& c = bvh.corners[nd.index + j];
                an[j] = 0.5 * (c[1] - c[0]).cross(c[2] - c[0]);
                cen[j] = (c[0] + c[1] + c[2]) / 3.0;
                const double a = an[j].norm();
                o.normal += an[j];
                o.area += a;
                acc += a * cen[j];
            }
            o.center = o.area > 0 ? Point(acc / o.area) : bvh.corners[nd.index][0];
            for (std::int32_t j = 0; j < nd.count; ++j) {
                const auto& c = bvh.corners[nd.index + j];
                C += an[j] * (cen[j] - o.center).transpose();
                for (int k = 0; k < 3; ++k) r = std::max(r, (c[k] - o.center).squaredNorm());
            }
            r = std::sqrt(r);
        } else {
            const WindingNode& L = w[nd.index];
            const WindingNode& R = w[nd.index + 1];
            o.area = L.area + R.area;
            o.center = o.area > 0 ? Point((L.area * L.center + R.area * R.center) / o.area) : L.center;
            o.normal = L.normal + R.normal;
            C = second[nd.index] + L.normal * (L.center - o.center).transpose() + second[nd.index + 1] +
                R.normal * (R.center - o.center).transpose();
            const double by_children = std::max(radius[nd.index] + (L.center - o.center).norm(),
                                                radius[nd.index + 1] + (R.center - o.center).norm());
            Vec3 far;
            for (int k = 0; k < 3; ++k)
                far[k] = std::max(o.center[k] - static_cast<double>(nd.lo[k]), static_cast<double>(nd.hi[k]) - o.center[k]);
            r = std::min(by_children, far.norm());
        }
        radius[i] = r;
        o.radius2 = r * r;
        o.sym[0] = C(0, 0);
        o.sym[1] = C(1, 1);
        o.sym[2] = C(2, 2);
        o.sym[3] = 0.5 * (C(0, 1) + C(1, 0));
        o.sym[4] = 0.5 * (C(0, 2) + C(2, 0));
        o.sym[5] = 0.5 * (C(1, 2) + C(2, 1));
    };
    parallel_for(nn, threads, [&](std::size_t i) {
        if (bvh.nodes[i].leaf()) node(i);
    });
    for (std::size_t i = nn; i-- > 0;)
        if (!bvh.nodes[i].leaf()) node(i);
    return w;
}

/// Winding number of q: fast when beta > 0 (far-field expansion beyond beta * radius), exact when beta <= 0.
inline double fast_winding_number(const TriangleBvh& bvh, const std::vector<WindingNode>& wn, const Point& q,
                                  double beta) {
    if (bvh.nodes.empty()) return 0.0;
    double omega = 0;
    std::int32_t stack[bvh_max_stack];
    int top = 0;
    stack[top++] = 0;
    const double beta2 = beta > 0 ? beta * beta : std::numeric_limits<double>::infinity();
    while (top > 0) {
        const std::int32_t i = stack[--top];
        const WindingNode& w = wn[i];
        const Vec3 r = w.center - q;
        const double d2 = r.squaredNorm();
        if (d2 > beta2 * w.radius2) {
            const double inv2 = 1.0 / d2;
            const double inv3 = inv2 * std::sqrt(inv2);
            const double* c = w.sym;
            const double rcr = c[0] * r[0] * r[0] + c[1] * r[1] * r[1] + c[2] * r[2] * r[2] +
                               2.0 * (c[3] * r[0] * r[1] + c[4] * r[0] * r[2] + c[5] * r[1] * r[2]);
            omega += (w.normal.dot(r) + (c[0] + c[1] + c[2]) - 3.0 * rcr * inv2) * inv3;
            continue;
        }
        const BvhNode& nd = bvh.nodes[i];
        if (nd.leaf()) {
            for (std::int32_t j = nd.index; j < nd.index + nd.count; ++j) {
                const auto& c = bvh.corners[j];
                omega += triangle_solid_angle(q, c[0], c[1], c[2]);
            }
        } else {
            stack[top++] = nd.index;
            stack[top++] = nd.index + 1;
        }
    }
    return omega * inv_four_pi;
}

}  // namespace detail
HEXGEN_NAMESPACE_END
