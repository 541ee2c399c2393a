// hexgen/geometry/surface_index.hpp
// SurfaceIndex: geometric queries on a triangle surface -- closest point, unsigned and signed distance,
// generalised winding number (inside/outside), projection.
//
// Input: a SurfaceMesh (any triangle soup: holes, self-intersections, several components and inconsistent
// orientation are allowed). The constructor copies it, marks degenerate (zero-area) and duplicate triangles
// as unused, repairs the orientation (orientation_repair.hpp) and builds
//   - a BVH over the used triangles (detail/triangle_bvh.hpp) for exact closest points,
//   - per-node dipole + second-order moments for the fast winding number (detail/fast_winding.hpp),
//   - a nanoflann kd-tree over the vertices of used triangles: the nearest vertex's triangle gives the
//     closest-point search its starting upper bound.
// Output of the queries:
//   closest_point       exact point, triangle id (of surface()), barycentrics, feature, distance
//   winding_number      fast hierarchical approximation (beta = SurfaceIndexOptions::winding_beta;
//                       winding_number_exact sums every triangle); inside() is winding >= 0.5
//   signed_distance     unsigned distance, NEGATIVE INSIDE; gradient (p - closest)/dist * sign
// All queries are const and thread-safe; the batch calls run on parallel_for (deterministic).
// Bad input (no triangles, only degenerate triangles, an invalid vertex index, a non-finite coordinate)
// throws hexgen::Error.
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <nanoflann.hpp>
#include <span>
#include <string>
#include <vector>

#include "../core/error.hpp"
#include "../core/parallel.hpp"
#include "../core/surface_mesh.hpp"
#include "closest_point_triangle.hpp"
#include "detail/fast_winding.hpp"
#include "detail/triangle_bvh.hpp"
#include "orientation_repair.hpp"
#include "polyline_projection.hpp"
#include "surface_report.hpp"

HEXGEN_NAMESPACE_BEGIN

struct SurfaceIndexOptions {
    bool repair_orientation = true;  ///< make components consistently oriented and outward (default on)
    double winding_beta = 2.0;       ///< far-field acceptance: a BVH node is expanded when |q - centre| > beta * radius
                                     ///< (<= 0: exact winding number everywhere; larger: slower, more accurate)
    int threads = 0;                 ///< threads for the build and for batch calls given threads = 0 (<= 0: all)
};

namespace detail {
/// Point cloud of surface vertices for nanoflann, with one used triangle (leaf order) per vertex.
struct VertexSeeds {
    std::vector<Point> points;
    std::vector<std::int32_t> leaf_triangle;
    std::size_t kdtree_get_point_count() const { return points.size(); }
    double kdtree_get_pt(std::size_t i, std::size_t d) const { return points[i][static_cast<int>(d)]; }
    template <class BBox>
    bool kdtree_get_bbox(BBox&) const {
        return false;
    }
    using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, VertexSeeds>, VertexSeeds,
                                                     3, std::uint32_t>;
    std::unique_ptr<Tree> tree;
};
}  // namespace detail

class SurfaceIndex {
public:
    /// Copies the surface, repairs it (see the file comment) and builds the search structures.
    explicit SurfaceIndex(const SurfaceMesh& surface, const SurfaceIndexOptions& options = {})
        : surface_(surface), options_(options) {
        build();
    }

    /// The repaired surface the queries use (same points and triangles as the input, flipped ones reordered).
    const SurfaceMesh& surface() const { return surface_; }
    /// What was repaired and what could not be.
    const SurfaceReport& report() const { return report_; }
    const SurfaceIndexOptions& options() const { return options_; }
    /// Bounding box of the surface's points, and its diagonal.
    Box bounding_box() const { return box_; }
    double diagonal() const { return box_.diagonal(); }
    /// True when triangle t takes part in the queries (false for degenerate and duplicate triangles).
    bool uses_triangle(Index t) const { return used_[check_triangle(t)] != 0; }

    /// Exact closest point on the used triangles.
    ClosestPoint closest_point(const Point& p) const {
        return closest_within(p, std::numeric_limits<double>::infinity());
    }
    /// Closest point closer than max_distance; triangle = invalid_index (distance = inf) if there is none.
    ClosestPoint closest_point(const Point& p, double max_distance) const {
        if (!(max_distance > 0)) return ClosestPoint{};
        return closest_within(p, max_distance * max_distance);
    }
    double unsigned_distance(const Point& p) const { return closest_point(p).distance; }

    /// Generalised winding number, fast hierarchical approximation (options().winding_beta).
    double winding_number(const Point& p) const {
        return detail::fast_winding_number(bvh_, winding_, p, options_.winding_beta);
    }
    /// Generalised winding number summed exactly over every used triangle (O(n); for checks).
    double winding_number_exact(const Point& p) const { return detail::fast_winding_number(bvh_, winding_, p, 0.0); }
    /// winding_number(p) >= 0.5.
    bool inside(const Point& p) const { return winding_number(p) >= 0.5; }

    /// Unsigned distance times the winding-number sign: negative inside.
    double signed_distance(const Point& p) const {
        const double d = unsigned_distance(p);
        return inside(p) ? -d : d;
    }
    /// Signed distance and its gradient (p - closest)/dist * sign. On the surface (dist = 0), where the gradient
    /// is undefined, it returns the outward unit normal of the closest triangle.
    double signed_distance(const Point& p, Eigen::Vector3d& gradient) const {
        const ClosestPoint c = closest_point(p);
        const double s = inside(p) ? -1.0 : 1.0;
        if (c.distance > 0)
            gradient = (p - c.point) * (s / c.distance);
        else
            gradient = normals_[c.triangle];
        return s * c.distance;
    }
    /// Projection onto the surface: the closest point.
    Point project(const Point& p) const { return closest_point(p).point; }

    /// Closest point over the given triangles only (any triangles of surface(), also unused ones; degenerate
    /// ones count by their edges). Ties keep the first in the list. Empty list or bad id -> hexgen::Error.
    ClosestPoint closest_point_on_triangles(const Point& p, std::span<const Index> triangles) const {
        if (triangles.empty()) throw Error("SurfaceIndex::closest_point_on_triangles: no triangles given");
        ClosestPoint best;
        for (const Index t : triangles) {
            const Tri& tr = surface_.triangles[check_triangle(t)];
            ClosestPoint c =
                closest_point_on_triangle(p, surface_.points[tr[0]], surface_.points[tr[1]], surface_.points[tr[2]]);
            if (c.distance < best.distance || best.triangle == invalid_index) {
                c.triangle = t;
                best = c;
            }
        }
        return best;
    }

    /// Batch closest points (out.size() == in.size()); threads = 0 uses options().threads.
    void closest_points(std::span<const Point> in, std::span<ClosestPoint> out, int threads = 0) const {
        if (in.size() != out.size()) throw Error("SurfaceIndex::closest_points: input and output sizes differ");
        parallel_for(in.size(), threads != 0 ? threads : options_.threads, [&](std::size_t i) { out[i] = closest_point(in[i]); }, 256);
    }
    /// Batch signed distances (out.size() == in.size()); threads = 0 uses options().threads.
    void signed_distances(std::span<const Point> in, std::span<double> out, int threads = 0) const {
        if (in.size() != out.size()) throw Error("SurfaceIndex::signed_distances: input and output sizes differ");
        parallel_for(in.size(), threads != 0 ? threads : options_.threads, [&](std::size_t i) { out[i] = signed_distance(in[i]); }, 256);
    }
    /// Batch winding numbers (out.size() == in.size()); threads = 0 uses options().threads.
    void winding_numbers(std::span<const Point> in, std::span<double> out, int threads = 0) const {
        if (in.size() != out.size()) throw Error("SurfaceIndex::winding_numbers: input and output sizes differ");
        parallel_for(in.size(), threads != 0 ? threads : options_.threads, [&](std::size_t i) { out[i] = winding_number(in[i]); }, 256);
    }

    /// Unit normal of triangle t, outward after repair (zero for a degenerate triangle).
    const Eigen::Vector3d& triangle_normal(Index t) const { return normals_[check_triangle(t)]; }

    /// Use the nearest-vertex seed (nanoflann) for closest-point searches (on by default; for measurements).
    void set_vertex_seeding(bool on) { seeding_ = on; }

private:
    Index check_triangle(Index t) const {
        if (t < 0 || t >= surface_.num_triangles())
            throw Error("SurfaceIndex: triangle id " + std::to_string(t) + " out of range",
                        ErrorLocation{{}, -1, -1, t});
        return t;
    }

    ClosestPoint closest_within(const Point& p, double bound2) const {
        std::int32_t best = -1;
        double best2 = bound2;
        if (seeding_ && seeds_) {
            std::uint32_t v = 0;
            double dv2 = 0;
            nanoflann::KNNResultSet<double, std::uint32_t> rs(1);
            rs.init(&v, &dv2);
            seeds_->tree->findNeighbors(rs, p.data(), nanoflann::SearchParams());
            const std::int32_t j = seeds_->leaf_triangle[v];
            const auto& c = bvh_.corners[j];
            const double d2 = detail::triangle_distance2(p, c[0], c[1], c[2]);
            if (d2 < best2) {
                best2 = d2;
                best = j;
            }
        }
        struct Entry {
            std::int32_t node;
            double d2;
        };
        Entry stack[detail::bvh_max_stack];
        int top = 0;
        const detail::BvhNode* nodes = bvh_.nodes.data();
        const double r2 = nodes[0].distance2(p);
        if (r2 < best2) stack[top++] = {0, r2};
        while (top > 0) {
            const Entry e = stack[--top];
            if (e.d2 >= best2) continue;
            const detail::BvhNode& nd = nodes[e.node];
            if (nd.leaf()) {
                for (std::int32_t j = nd.index; j < nd.index + nd.count; ++j) {
                    const auto& c = bvh_.corners[j];
                    const double d2 = detail::triangle_distance2(p, c[0], c[1], c[2]);
                    if (d2 < best2) {
                        best2 = d2;
                        best = j;
                    }
                }
                continue;
            }
            const std::int32_t a = nd.index, b = nd.index + 1;
            const double da = nodes[a].distance2(p), db = nodes[b].distance2(p);
            if (da <= db) {
                if (db < best2) stack[top++] = {b, db};
                if (da < best2) stack[top++] = {a, da};
            } else {
                if (da < best2) stack[top++] = {a, da};
                if (db < best2) stack[top++] = {b, db};
            }
        }
        if (best < 0) return ClosestPoint{};
        const auto& c = bvh_.corners[best];
        ClosestPoint r = closest_point_on_triangle(p, c[0], c[1], c[2]);
        r.triangle = bvh_.order[best];
        return r;
    }

    void build() {
        const Index nt = surface_.num_triangles(), nv = surface_.num_points();
        if (nt == 0) throw Error("SurfaceIndex: the surface has no triangles");
        for (Index v = 0; v < nv; ++v)
            if (!surface_.points[v].allFinite())
                throw Error("SurfaceIndex: vertex " + std::to_string(v) + " has a non-finite coordinate",
                            ErrorLocation{{}, -1, -1, v});
        for (Index t = 0; t < nt; ++t)
            for (int k = 0; k < 3; ++k)
                if (surface_.triangles[t][k] < 0 || surface_.triangles[t][k] >= nv)
                    throw Error("SurfaceIndex: triangle " + std::to_string(t) + " has vertex index " +
                                    std::to_string(surface_.triangles[t][k]) + " out of range [0, " +
                                    std::to_string(nv) + ")",
                                ErrorLocation{{}, -1, -1, t});
        box_ = surface_.bounding_box();
        report_ = SurfaceReport{};
        report_.triangles = nt;

        // degenerate and duplicate triangles
        used_.assign(static_cast<std::size_t>(nt), 1);
        for (Index t = 0; t < nt; ++t) {
            const Tri& tr = surface_.triangles[t];
            if (tr[0] == tr[1] || tr[1] == tr[2] || tr[2] == tr[0] ||
                is_degenerate_triangle(surface_.points[tr[0]], surface_.points[tr[1]], surface_.points[tr[2]])) {
                used_[t] = 0;
                ++report_.degenerate_triangles;
            }
        }
        if (report_.degenerate_triangles == nt)
            throw Error("SurfaceIndex: all " + std::to_string(nt) + " triangles are degenerate (zero area)");
        {
            std::vector<std::array<Index, 4>> keys;
            keys.reserve(static_cast<std::size_t>(nt));
            for (Index t = 0; t < nt; ++t) {
                if (!used_[t]) continue;
                Tri s = surface_.triangles[t];
                std::sort(s.begin(), s.end());
                keys.push_back({s[0], s[1], s[2], t});
            }
            std::sort(keys.begin(), keys.end());
            for (std::size_t i = 1; i < keys.size(); ++i)
                if (keys[i][0] == keys[i - 1][0] && keys[i][1] == keys[i - 1][1] && keys[i][2] == keys[i - 1][2]) {
                    used_[keys[i][3]] = 0;
                    ++report_.duplicate_triangles;
                }
        }
        report_.used_triangles = nt - report_.degenerate_triangles - report_.duplicate_triangles;

        repair_orientation(surface_, used_, report_, options_.repair_orientation, options_.threads);

        normals_.resize(static_cast<std::size_t>(nt));
        for (Index t = 0; t < nt; ++t) {
            const Tri& tr = surface_.triangles[t];
            const Vec3 n = (surface_.points[tr[1]] - surface_.points[tr[0]])
                               .cross(surface_.points[tr[2]] - surface_.points[tr[0]]);
            normals_[t] = used_[t] && n.norm() > 0 ? Vec3(n.normalized()) : Vec3::Zero();
        }

        std::vector<Index> ids;
        ids.reserve(static_cast<std::size_t>(report_.used_triangles));
        for (Index t = 0; t < nt; ++t)
            if (used_[t]) ids.push_back(t);
        bvh_.build(surface_.points, surface_.triangles, ids);
        winding_ = detail::build_winding_nodes(bvh_);

        // nearest-vertex seeds
        auto seeds = std::make_shared<detail::VertexSeeds>();
        std::vector<std::int32_t> first(static_cast<std::size_t>(nv), -1);
        for (std::size_t j = 0; j < bvh_.order.size(); ++j)
            for (const Index v : surface_.triangles[bvh_.order[j]])
                if (first[v] < 0) first[v] = static_cast<std::int32_t>(j);
        for (Index v = 0; v < nv; ++v)
            if (first[v] >= 0) {
                seeds->points.push_back(surface_.points[v]);
                seeds->leaf_triangle.push_back(first[v]);
            }
        seeds->tree = std::make_unique<detail::VertexSeeds::Tree>(3, *seeds,
                                                                  nanoflann::KDTreeSingleIndexAdaptorParams(16));
        seeds_ = std::move(seeds);
    }

    SurfaceMesh surface_;
    SurfaceIndexOptions options_;
    SurfaceReport report_;
    Box box_;
    std::vector<std::uint8_t> used_;
    std::vector<Vec3> normals_;
    detail::TriangleBvh bvh_;
    std::vector<detail::WindingNode> winding_;
    std::shared_ptr<const detail::VertexSeeds> seeds_;
    bool seeding_ = true;
};

HEXGEN_NAMESPACE_END
