// Private helper of validate.hpp: the geometric part of the hanging-node (T-junction) search.
//
//   point_triangle_distance_sq(p, a, b, c)  squared distance from p to the closed triangle abc
//   point_quad_distance_sq(p, q)            squared distance from p to a (possibly warped) quad, taken as
//                                           the 4 triangles fanned around its centre (the same split the
//                                           volume check uses)
//   PointGrid                               a uniform grid over a set of points (CSR cell lists) that lists
//                                           the points inside an axis-aligned box
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "../../core/types.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail {

/// Squared distance from p to triangle abc (closest-point regions, after Ericson, "Real-Time Collision
/// Detection", 5.1.5). Works for degenerate triangles too.
inline double point_triangle_distance_sq(const Point& p, const Point& a, const Point& b, const Point& c) {
    const Vec3 ab = b - a, ac = c - a, ap = p - a;
    const double d1 = ab.dot(ap), d2 = ac.dot(ap);
    if (d1 <= 0 && d2 <= 0) return ap.squaredNorm();
    const Vec3 bp = p - b;
    const double d3 = ab.dot(bp), d4 = ac.dot(bp);
    if (d3 >= 0 && d4 <= d3) return bp.squaredNorm();
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) {
        const double v = d1 / (d1 - d3);
        return (ap - v * ab).squaredNorm();
    }
    const Vec3 cp = p - c;
    const double d5 = ab.dot(cp), d6 = ac.dot(cp);
    if (d6 >= 0 && d5 <= d6) return cp.squaredNorm();
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) {
        const double w = d2 / (d2 - d6);
        return (ap - w * ac).squaredNorm();
    }
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
        const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (bp - w * (c - b)).squaredNorm();
    }
    const double denom = va + vb + vc;
    if (!(std::abs(denom) > 0)) {  // degenerate (collinear) triangle: distance to its edges
        auto seg = [&](const Point& s, const Point& t) {
            const Vec3 st = t - s;
            const double l2 = st.squaredNorm();
            const double u = l2 > 0 ? std::clamp((p - s).dot(st) / l2, 0.0, 1.0) : 0.0;
            return (p - (s + u * st)).squaredNorm();
        };
        return std::min({seg(a, b), seg(b, c), seg(c, a)});
    }
    const double v = vb / denom, w = vc / denom;
    return (ap - ab * v - ac * w).squaredNorm();
}

/// Squared distance from p to the quad q0 q1 q2 q3, fanned into 4 triangles around its centre.
inline double point_quad_distance_sq(const Point& p, const std::array<Point, 4>& q) {
    const Point c = 0.25 * (q[0] + q[1] + q[2] + q[3]);
    double d = point_triangle_distance_sq(p, c, q[0], q[1]);
    d = std::min(d, point_triangle_distance_sq(p, c, q[1], q[2]));
    d = std::min(d, point_triangle_distance_sq(p, c, q[2], q[3]));
    d = std::min(d, point_triangle_distance_sq(p, c, q[3], q[0]));
    return d;
}

/// Uniform grid over points: cell lists in CSR form. for_each_in_box visits every point whose cell
/// overlaps the box (a superset of the points inside it).
struct PointGrid {
    Point origin = Point::Zero();
    double inv_h = 1.0;
    std::array<std::int64_t, 3> dims{1, 1, 1};
    std::vector<std::uint32_t> cell_start;  ///< size cells+1
    std::vector<std::uint32_t> items;       ///< point ids (the ids given to build) by cell

    std::int64_t cell_of(double x, int axis) const {
        const double t = std::floor((x - origin[axis]) * inv_h);
        return std::clamp<std::int64_t>(static_cast<std::int64_t>(std::clamp(t, -1.0, 9.0e15)), 0, dims[axis] - 1);
    }
    std::size_t flat(std::int64_t i, std::int64_t j, std::int64_t k) const {
        return static_cast<std::size_t>((k * dims[1] + j) * dims[0] + i);
    }

    /// Builds the grid over pts[ids[i]] with cells of edge about `h` (grown so the grid has at most
    /// about 4 cells per point).
    void build(const std::vector<Point>& pts, const std::vector<std::uint32_t>& ids, double h) {
        Box b;
        for (std::uint32_t id : ids) b.extend(pts[id]);
        if (b.empty()) {
            cell_start.assign(2, 0);
            items.clear();
            return;
        }
        const Vec3 ext = (b.hi - b.lo).cwiseMax(Vec3::Constant(1e-300));
        if (!(h > 0) || !std::isfinite(h)) h = ext.maxCoeff();
        const double max_cells = 4.0 * static_cast<double>(ids.size()) + 64.0;
        for (;;) {
            const double cells = std::ceil(ext.x() / h + 1) * std::ceil(ext.y() / h + 1) * std::ceil(ext.z() / h + 1);
            if (cells <= max_cells) break;
            h *= std::max(1.1, std::cbrt(cells / max_cells));
        }
        origin = b.lo;
        inv_h = 1.0 / h;
        for (int a = 0; a < 3; ++a) dims[a] = static_cast<std::int64_t>(std::floor(ext[a] / h)) + 1;
        const std::size_t ncell = static_cast<std::size_t>(dims[0] * dims[1] * dims[2]);
        cell_start.assign(ncell + 1, 0);
        std::vector<std::uint32_t> cell(ids.size());
        for (std::size_t i = 0; i < ids.size(); ++i) {
            const Point& p = pts[ids[i]];
            cell[i] = static_cast<std::uint32_t>(flat(cell_of(p.x(), 0), cell_of(p.y(), 1), cell_of(p.z(), 2)));
            ++cell_start[cell[i] + 1];
        }
        for (std::size_t c = 1; c <= ncell; ++c) cell_start[c] += cell_start[c - 1];
        items.resize(ids.size());
        std::vector<std::uint32_t> fill(cell_start.begin(), cell_start.end() - 1);
        for (std::size_t i = 0; i < ids.size(); ++i) items[fill[cell[i]]++] = ids[i];
    }

    template <class F>
    void for_each_in_box(const Point& lo, const Point& hi, F&& f) const {
        if (items.empty()) return;
        const std::int64_t i0 = cell_of(lo.x(), 0), i1 = cell_of(hi.x(), 0);
        const std::int64_t j0 = cell_of(lo.y(), 1), j1 = cell_of(hi.y(), 1);
        const std::int64_t k0 = cell_of(lo.z(), 2), k1 = cell_of(hi.z(), 2);
        for (std::int64_t k = k0; k <= k1; ++k)
            for (std::int64_t j = j0; j <= j1; ++j)
                for (std::int64_t i = i0; i <= i1; ++i) {
                    const std::size_t c = flat(i, j, k);
                    for (std::uint32_t s = cell_start[c]; s < cell_start[c + 1]; ++s) f(items[s]);
                }
    }
};

}  // namespace detail
HEXGEN_NAMESPACE_END
