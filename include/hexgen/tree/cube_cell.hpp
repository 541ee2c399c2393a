// hexgen/tree/cube_cell.hpp
// CubeCell: the octree cell policy. The roots are a grid of equal cubes enclosing a bounding box with a margin.
//
// Input: the surface's bounding box and CubeCellOptions. Output (CellPolicy): the root cubes as integer
// parallelepipeds (unit lattice cubes, axes = identity), origin() and unit() (= the root edge in world units),
// and locate_root(point).
// Margin: every side of the box is pushed out by margin * diagonal (default 5%) plus one cell of
// finest_level (the edge of a root divided by 2^finest_level), then the grid of cubes is centred on that
// enlarged box. With root_edge = 0 the edge is the smallest one whose grid has at most max_roots cubes
// (max_roots = 1: a single cube, a plain octree).
#pragma once
#include <algorithm>
#include <cmath>
#include <span>
#include <vector>

#include "../core/error.hpp"
#include "cell_policy.hpp"
#include "detail/morton.hpp"

HEXGEN_NAMESPACE_BEGIN

struct CubeCellOptions {
    double margin = 0.05;     ///< margin per side, as a fraction of the box diagonal; default 0.05
    int finest_level = 0;     ///< also add one cell of this level to the margin (0: none); default 0
    double root_edge = 0.0;   ///< world edge of a root cube; 0: derive it from max_roots; default 0
    int max_roots = 1;        ///< when root_edge == 0, the most root cubes allowed; default 1 (one cube)
};

class CubeCell {
public:
    explicit CubeCell(const Box& box, CubeCellOptions options = {}) {
        if (box.empty()) throw Error("CubeCell: empty bounding box");
        if (options.margin < 0) throw Error("CubeCell: negative margin");
        if (options.root_edge < 0 || options.max_roots < 1) throw Error("CubeCell: root_edge must be >= 0 and max_roots >= 1");
        const double diag = std::max(box.diagonal(), 1e-300);
        Eigen::Vector3d ext0 = box.hi - box.lo;
        // the margin includes one finest cell, whose size depends on the edge: the edge is a fixed point
        // e >= g(e) of g(e) = edge_for(box grown by margin(e)); iterating g from a feasible e stays feasible.
        auto grown = [&](double e) {
            double m = options.margin * diag;
            if (options.finest_level > 0) m += e / std::ldexp(1.0, options.finest_level);
            return Eigen::Vector3d(ext0 + Eigen::Vector3d::Constant(2 * m));
        };
        double edge = options.root_edge;
        if (edge <= 0) {
            auto g = [&](double e) { return edge_for(grown(e), options.max_roots); };
            edge = g(0);
            if (options.finest_level > 0) {
                double e = edge / std::max(0.05, 1.0 - 4.0 / std::ldexp(1.0, options.finest_level));
                if (e >= g(e)) {
                    for (int iter = 0; iter < 40; ++iter) e = g(e);
                    edge = e;
                } else {
                    for (int iter = 0; iter < 40; ++iter) edge = std::max(edge, g(edge));
                }
            }
        }
        const Eigen::Vector3d ext = grown(edge);
        for (int d = 0; d < 3; ++d) n_[d] = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(ext[d] / edge - 1e-9)));
        if (n_[0] * n_[1] * n_[2] > 50'000'000) throw Error("CubeCell: too many root cubes (root_edge too small)");
        unit_ = edge;
        const Eigen::Vector3d grid(n_[0] * edge, n_[1] * edge, n_[2] * edge);
        origin_ = box.center() - 0.5 * grid;
        // roots in Morton order of their grid position
        std::vector<std::pair<std::uint64_t, IVec3>> order;
        for (std::int64_t k = 0; k < n_[2]; ++k)
            for (std::int64_t j = 0; j < n_[1]; ++j)
                for (std::int64_t i = 0; i < n_[0]; ++i)
                    order.push_back({detail::morton_encode(i, j, k), IVec3{i, j, k}});
        std::sort(order.begin(), order.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
        grid_index_.assign(static_cast<std::size_t>(n_[0] * n_[1] * n_[2]), -1);
        for (const auto& [m, c] : order) {
            grid_index_[static_cast<std::size_t>((c[2] * n_[1] + c[1]) * n_[0] + c[0])] = static_cast<std::int32_t>(roots_.size());
            roots_.push_back(RootCell{c, {IVec3{1, 0, 0}, IVec3{0, 1, 0}, IVec3{0, 0, 1}}});
        }
    }

    std::span<const RootCell> roots() const { return roots_; }
    Point origin() const { return origin_; }
    double unit() const { return unit_; }
    /// Root edge in world units.
    double root_edge() const { return unit_; }
    /// Number of root cubes along x, y, z.
    IVec3 grid_size() const { return n_; }
    /// The box covered by the roots.
    Box domain() const {
        Box b;
        b.lo = origin_;
        b.hi = origin_ + unit_ * Point(double(n_[0]), double(n_[1]), double(n_[2]));
        return b;
    }
    std::int32_t locate_root(const Point& x) const {
        const Eigen::Vector3d y = (x - origin_) / unit_;
        IVec3 c;
        for (int d = 0; d < 3; ++d) {
            if (!(y[d] >= 0.0 && y[d] <= double(n_[d]))) return -1;
            c[d] = std::min<std::int64_t>(static_cast<std::int64_t>(std::floor(y[d])), n_[d] - 1);
        }
        return grid_index_[static_cast<std::size_t>((c[2] * n_[1] + c[1]) * n_[0] + c[0])];
    }

private:
    static double edge_for(const Eigen::Vector3d& ext, int max_roots) {
        double best = ext.maxCoeff();
        for (int d = 0; d < 3; ++d)
            for (int k = 1; k <= max_roots; ++k) {
                const double e = ext[d] / k;
                if (e >= best) continue;
                double count = 1;
                for (int q = 0; q < 3; ++q) count *= std::max(1.0, std::ceil(ext[q] / e - 1e-9));
                if (count <= max_roots) best = e;
            }
        return best;
    }
    std::vector<RootCell> roots_;
    std::vector<std::int32_t> grid_index_;
    IVec3 n_{1, 1, 1};
    Point origin_ = Point::Zero();
    double unit_ = 1.0;
};

HEXGEN_NAMESPACE_END
