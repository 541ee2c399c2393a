// hexgen/features/feature_core_constraint.hpp
// FeatureCoreConstraint: the move rule that lets the core boundary smoothing (boundary/core_boundary_smooth.hpp)
// run with sharp features. The umbrella steps round the core's edges and corners, which are where the feature
// chains go after the projection; with this constraint, a core boundary vertex whose closest surface point lies
// near a feature
//   - corner (within corner_radius finest edges): does not move;
//   - curve (within curve_radius finest edges): moves only parallel to the curve (the umbrella step projected
//     onto the tangent of the nearest curve segment), or not at all when `slide` is off;
// every other vertex moves as the smoothing decides. The smoothing's own guards (quality, distance, slide,
// thickness) still apply to every move.
//
//   FeatureCoreConstraint c(core, surface_index, feature_set, finest_edge, options);
//   smooth_core_boundary(core, smooth_options, surface_index, c);
//   c.fixed(), c.sliding(): how many boundary vertices were constrained.
// Input: the core (boundary quads listed), anything with closest_point(Point).point (the SurfaceIndex), the
// FeatureSet of that surface, the finest cell edge (world units). The vertex classes are decided once, from the
// positions on construction. Cost: one closest-point query per core boundary vertex and a hash grid of the
// curve segments (cell = the larger radius).
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <unordered_map>
#include <vector>

#include "../core/error.hpp"
#include "../core/hex_mesh.hpp"
#include "feature_set.hpp"

HEXGEN_NAMESPACE_BEGIN

struct FeatureCoreConstraintOptions {
    double curve_radius = 2.0;   ///< finest edges: a vertex whose closest surface point is this near a curve slides
                                 ///< along it only. Default 2 (measured against 1, 1.5 and 3: CoreStage::feature_rounds).
    double corner_radius = 2.0;  ///< finest edges: ... this near a corner is fixed. Default 2.
    bool slide = true;           ///< vertices near a curve move parallel to it (off: they are fixed). Default on.
};

class FeatureCoreConstraint {
public:
    enum class Kind : std::uint8_t { free = 0, slide = 1, fixed = 2 };

    template <class Surface>
    FeatureCoreConstraint(const HexMesh& core, const Surface& surface, const FeatureSet& fs, double finest_edge,
                          const FeatureCoreConstraintOptions& opt = {})
        : kind_(core.points.size(), Kind::free), tangent_(core.points.size(), Vec3::Zero()) {
        if (!(finest_edge > 0) || !std::isfinite(finest_edge))
            throw Error("feature core constraint: the finest edge must be positive");
        if (opt.curve_radius < 0 || opt.corner_radius < 0)
            throw Error("feature core constraint: radii must not be negative");
        const double rc = opt.curve_radius * finest_edge, rk = opt.corner_radius * finest_edge;
        cell_ = std::max({rc, rk, 1e-12});
        // curve segments into the grid (sampled at half a grid cell, so every cell a segment crosses is listed)
        for (std::size_t c = 0; c < fs.curves.size(); ++c) {
            const std::vector<Point>& p = fs.curves[c].points;
            for (std::size_t i = 0; i + 1 < p.size(); ++i) {
                const Index id = static_cast<Index>(seg_a_.size());
                seg_a_.push_back(p[i]);
                seg_b_.push_back(p[i + 1]);
                const double len = (p[i + 1] - p[i]).norm();
                const int n = 1 + static_cast<int>(std::ceil(2 * len / cell_));
                std::int64_t last = std::numeric_limits<std::int64_t>::min();
                for (int k = 0; k <= n; ++k) {
                    const std::int64_t key = key_of(p[i] + (static_cast<double>(k) / n) * (p[i + 1] - p[i]));
                    if (key == last) continue;
                    last = key;
                    std::vector<Index>& b = grid_[key];
                    if (b.empty() || b.back() != id) b.push_back(id);
                }
            }
        }
        std::vector<Point> corners;
        for (const Index k : fs.corners) corners.push_back(fs_point(fs, k));
        std::vector<std::uint8_t> seen(core.points.size(), 0);
        for (const BoundaryQuad& q : core.boundary)
            for (const Index v : q.nodes) {
                if (seen[v]) continue;
                seen[v] = 1;
                const Point foot = surface.closest_point(core.points[v]).point;
                bool corner = false;
                for (const Point& k : corners) corner = corner || (k - foot).norm() <= rk;
                if (corner) {
                    kind_[v] = Kind::fixed, ++fixed_;
                    continue;
                }
                Vec3 t;
                if (rc > 0 && nearest_tangent(foot, rc, t)) {
                    if (opt.slide) kind_[v] = Kind::slide, tangent_[v] = t, ++sliding_;
                    else kind_[v] = Kind::fixed, ++fixed_;
                }
            }
    }

    /// The smoothing's hook: false = v does not move; otherwise `target` (the umbrella step's position) is
    /// replaced by the allowed position.
    bool adjust(Index v, const Point& old, Point& target) const {
        switch (kind_[static_cast<std::size_t>(v)]) {
            case Kind::free: return true;
            case Kind::fixed: return false;
            case Kind::slide: {
                const Vec3& t = tangent_[static_cast<std::size_t>(v)];
                target = old + (target - old).dot(t) * t;
                return true;
            }
        }
        return true;
    }
    Kind kind(Index v) const { return kind_[static_cast<std::size_t>(v)]; }
    Index fixed() const { return fixed_; }
    Index sliding() const { return sliding_; }

private:
    std::vector<Kind> kind_;
    std::vector<Vec3> tangent_;
    std::vector<Point> seg_a_, seg_b_;
    std::unordered_map<std::int64_t, std::vector<Index>> grid_;
    double cell_ = 1;
    Index fixed_ = 0, sliding_ = 0;

    static Point fs_point(const FeatureSet& fs, Index corner) {
        // a corner is a surface vertex that some curve starts or ends at (or passes through); its position from there
        for (const FeatureCurve& c : fs.curves)
            for (std::size_t i = 0; i < c.vertices.size(); ++i)
                if (c.vertices[i] == corner) return c.points[i];
        return Point::Constant(std::numeric_limits<double>::infinity());  // an isolated corner: never near
    }
    std::int64_t cell_coord(double x) const { return static_cast<std::int64_t>(std::floor(x / cell_)); }
    static std::int64_t pack(std::int64_t i, std::int64_t j, std::int64_t k) {
        constexpr std::int64_t m = (std::int64_t{1} << 21) - 1;
        return (i & m) | ((j & m) << 21) | ((k & m) << 42);
    }
    std::int64_t key_of(const Point& p) const { return pack(cell_coord(p.x()), cell_coord(p.y()), cell_coord(p.z())); }
    /// The unit tangent of the curve segment nearest to p, when one lies within r (<= the grid cell).
    bool nearest_tangent(const Point& p, double r, Vec3& t) const {
        const std::int64_t ci = cell_coord(p.x()), cj = cell_coord(p.y()), ck = cell_coord(p.z());
        double best = r * r;
        Index arg = invalid_index;
        for (std::int64_t i = ci - 1; i <= ci + 1; ++i)
            for (std::int64_t j = cj - 1; j <= cj + 1; ++j)
                for (std::int64_t k = ck - 1; k <= ck + 1; ++k) {
                    const auto it = grid_.find(pack(i, j, k));
                    if (it == grid_.end()) continue;
                    for (const Index s : it->second) {
                        const Vec3 d = seg_b_[s] - seg_a_[s];
                        const double l2 = d.squaredNorm();
                        const double u = l2 > 0 ? std::clamp((p - seg_a_[s]).dot(d) / l2, 0.0, 1.0) : 0.0;
                        const double d2 = (p - (seg_a_[s] + u * d)).squaredNorm();
                        if (d2 <= best && l2 > 0) best = d2, arg = s;
                    }
                }
        if (arg == invalid_index) return false;
        t = (seg_b_[arg] - seg_a_[arg]).normalized();
        return true;
    }
};

HEXGEN_NAMESPACE_END
