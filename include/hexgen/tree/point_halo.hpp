// hexgen/tree/point_halo.hpp
// PointHalo: a refinement criterion that splits cells below a level whose centre lies within
// radius + half the cell diagonal of any of a set of points (a union of balls, so the cells the balls
// meet). The points sit in a uniform hash grid of cell `radius`, so one test looks at 27 buckets.
// Used by the tree stage for MeshOptions::refine_points (the topology retry's local refinement around the
// input samples the core missed, boundary/core_misses.hpp). No points: never splits.
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <unordered_map>
#include <vector>

#include "../core/types.hpp"
#include "cell_view.hpp"

HEXGEN_NAMESPACE_BEGIN

/// Points in a uniform hash grid, for "is any point within r of q" queries with r <= the grid's cell.
class PointGrid {
public:
    PointGrid() = default;
    /// cell: bucket edge (world, > 0); queries reach at most one bucket beyond the query's own.
    PointGrid(std::vector<Point> points, double cell) : points_(std::move(points)), cell_(cell) {
        if (!(cell_ > 0)) cell_ = 1.0;
        for (std::size_t i = 0; i < points_.size(); ++i) buckets_[key(points_[i])].push_back(static_cast<std::uint32_t>(i));
    }
    bool empty() const { return points_.empty(); }
    std::size_t size() const { return points_.size(); }
    double cell() const { return cell_; }
    /// Is any point within r of q? r may exceed the cell: then the search covers more buckets.
    bool any_within(const Point& q, double r) const {
        if (points_.empty()) return false;
        const double r2 = r * r;
        const double span = std::ceil(r / cell_);
        if (!(span < 64) || std::pow(2 * span + 1, 3) > static_cast<double>(points_.size())) {  // large r: scan all
            for (const Point& p : points_)
                if ((p - q).squaredNorm() <= r2) return true;
            return false;
        }
        const int reach = std::max(1, static_cast<int>(span));
        const auto c = coords(q);
        for (int dx = -reach; dx <= reach; ++dx)
            for (int dy = -reach; dy <= reach; ++dy)
                for (int dz = -reach; dz <= reach; ++dz) {
                    const auto it = buckets_.find(pack(c[0] + dx, c[1] + dy, c[2] + dz));
                    if (it == buckets_.end()) continue;
                    for (std::uint32_t i : it->second)
                        if ((points_[i] - q).squaredNorm() <= r2) return true;
                }
        return false;
    }

private:
    std::array<std::int64_t, 3> coords(const Point& p) const {
        return {static_cast<std::int64_t>(std::floor(p.x() / cell_)), static_cast<std::int64_t>(std::floor(p.y() / cell_)),
                static_cast<std::int64_t>(std::floor(p.z() / cell_))};
    }
    static std::uint64_t pack(std::int64_t x, std::int64_t y, std::int64_t z) {
        const auto m = [](std::int64_t v) { return static_cast<std::uint64_t>(v + (1 << 20)) & 0x1FFFFF; };
        return (m(x) << 42) | (m(y) << 21) | m(z);
    }
    std::uint64_t key(const Point& p) const {
        const auto c = coords(p);
        return pack(c[0], c[1], c[2]);
    }
    std::vector<Point> points_;
    double cell_ = 1.0;
    std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> buckets_;
};

/// The first point of every occupied cube of edge `cell` (world, > 0), in input order: a set whose balls of
/// radius r + cell * sqrt(3) cover the balls of radius r of the input.
inline std::vector<Point> thin_points(const std::vector<Point>& points, double cell) {
    if (!(cell > 0)) return points;
    std::vector<Point> out;
    std::unordered_map<std::uint64_t, char> seen;
    for (const Point& p : points) {
        const auto m = [&](double v) { return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(v / cell)) + (1 << 20)) & 0x1FFFFF; };
        if (seen.emplace((m(p.x()) << 42) | (m(p.y()) << 21) | m(p.z()), 1).second) out.push_back(p);
    }
    return out;
}

/// Split cells below `level` that a ball of `radius` around any point of `grid` meets (centre within
/// radius + half the diagonal). grid == nullptr or empty: never splits.
struct PointHalo {
    const PointGrid* grid = nullptr;
    int level = 0;
    double radius = 0.0;
    bool operator()(const CellView& c) const {
        if (grid == nullptr || grid->empty() || c.level >= level) return false;
        return grid->any_within(c.center, radius + 0.5 * c.diagonal);
    }
};

HEXGEN_NAMESPACE_END
