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
    Point center;
    double radius;
    Vec3 normal;
    double area;
    Eigen::Matrix3d second;  ///< C_ij
};

/// Node moments, bottom up (children have larger indices than parents).
inline std::vector<WindingNode> build_winding_nodes(const TriangleBvh& bvh) {
    std::vector<WindingNode> w(bvh.nodes.size());
    for (std::size_t i = bvh.nodes.size(); i-- > 0;) {
        const BvhNode& nd = bvh.nodes[i];
        WindingNode& o = w[i];
        o.normal.setZero();
        o.second.setZero();
        o.area = 0;
        o.radius = 0;
        if (nd.leaf()) {
            Point acc = Point::Zero();
            for (std::int32_t j = nd.index; j < nd.index + nd.count; ++j) {
                const auto& c = bvh.corners[j];
                const Vec3 an = 0.5 * (c[1] - c[0]).cross(c[2] - c[0]);
                const double a = an.norm();
                o.normal += an;
                o.area += a;
                acc += a * (c[0] + c[1] + c[2]) / 3.0;
            }
            o.center = o.area > 0 ? Point(acc / o.area) : bvh.corners[nd.index][0];
            for (std::int32_t j = nd.index; j < nd.index + nd.count; ++j) {
                const auto& c = bvh.corners[j];
                const Vec3 an = 0.5 * (c[1] - c[0]).cross(c[2] - c[0]);
                o.second += an * ((c[0] + c[1] + c[2]) / 3.0 - o.center).transpose();
                for (int k = 0; k < 3; ++k) o.radius = std::max(o.radius, (c[k] - o.center).norm());
            }
        } else {
            const WindingNode& l = w[nd.index];
            const WindingNode& r = w[nd.index + 1];
            o.area = l.area + r.area;
            o.center = o.area > 0 ? Point((l.area * l.center + r.area * r.center) / o.area) : l.center;
            o.normal = l.normal + r.normal;
            o.second = l.second + l.normal * (l.center - o.center).transpose() + r.second +
                       r.normal * (r.center - o.center).transpose();
            const double by_children =
                std::max(l.radius + (l.center - o.center).norm(), r.radius + (r.center - o.center).norm());
            double by_box = 0;
            for (int cx = 0; cx < 2; ++cx)
                for (int cy = 0; cy < 2; ++cy)
                    for (int cz = 0; cz < 2; ++cz) {
                        const Point q(cx ? nd.hi[0] : nd.lo[0], cy ? nd.hi[1] : nd.lo[1], cz ? nd.hi[2] : nd.lo[2]);
                        by_box = std::max(by_box, (q - o.center).norm());
                    }
            o.radius = std::min(by_children, by_box);
        }
    }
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
        if (d2 > beta2 * w.radius * w.radius) {
            const double inv = 1.0 / std::sqrt(d2);
            const double inv3 = inv * inv * inv;
            omega += w.normal.dot(r) * inv3 + w.second.trace() * inv3 -
                     3.0 * r.dot(w.second * r) * inv3 * inv * inv;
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
