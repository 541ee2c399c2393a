// hexgen/geometry/surface_index.hpp
// SurfaceIndex: geometric queries on a triangle surface -- closest point, unsigned and signed distance,
// generalised winding number (inside/outside), projection.
//
// Input: a SurfaceMesh (any triangle soup: holes, self-intersections, several components and inconsistent
// orientation are allowed). The constructor copies it, marks degenerate (zero-area) and duplicate triangles
// as unused, repairs the orientation (orientation_repair.hpp) and builds
//   - a BVH over the used triangles (detail/triangle_bvh.hpp) for exact closest points: a 4-wide float-box
//     traversal (SSE where available), nearest child first, from the previous batch answer as first bound;
//     its leaves' triangles are tested four at a time in float (detail/triangle_packet.hpp) and only those the
//     float test cannot rule out are evaluated exactly in double,
//   - per-node dipole + second-order moments for the fast winding number (detail/fast_winding.hpp),
//   - a nanoflann kd-tree over the vertices of used triangles (built on first use): nearest_vertex(), and,
//     when SurfaceIndexOptions::seed_with_nearest_vertex is set, the starting bound of closest-point searches.
// Batch calls visit large inputs in Morton order and start each search from the previous answer.
// Output of the queries:
//   closest_point       exact point, triangle id (of surface()), barycentrics, feature, distance
//   winding_number      fast hierarchical approximation (beta = SurfaceIndexOptions::winding_beta;
//                       winding_number_exact sums every triangle); inside() is winding >= 0.5. With beta = 2
//                       the error off the surface (> 1% of the diagonal) was at most 0.06 on the public
//                       closed models (tests/geometry/test_winding.cpp), well inside the 0.5 margin; the
//                       exact sum is 0 / 1 to 1e-12 there.
//   signed_distance     unsigned distance, NEGATIVE INSIDE; gradient (p - closest)/dist * sign
// All queries are const and thread-safe; the batch calls run on parallel_for (deterministic). Among equally
// close triangles the one found is fixed (smallest BVH leaf position), so single and batch calls, on any
// thread count, return the same triangle, barycentrics and feature.
// Bad input (no triangles, only degenerate triangles, an invalid vertex index, a non-finite coordinate)
// throws hexgen::Error.
#pragma once
#include <algorithm>
#include <array>
#include <bit>
#include <limits>
#include <cmath>
#include <cstdint>
#include <memory>
#include <mutex>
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
    bool seed_with_nearest_vertex = false; ///< start each closest-point search from the nearest vertex's triangle
                                     ///< (nanoflann kd-tree); off by default: measured slower than the BVH's own
                                     ///< nearest-child-first descent (see bench/surface_index.cpp)
    /// Closest-point queries only: no orientation analysis or repair (repair_orientation is ignored; the
    /// report's edge counts stay 0) and no winding-number moments (winding_number, inside and the signed
    /// distances throw hexgen::Error). Closest points are the same as with the full index built with
    /// repair_orientation = false. For indexes rebuilt often (the reach step's index of the mesh boundary).
    /// Default false.
    bool closest_only = false;
};

namespace detail {
/// Point cloud of surface vertices for nanoflann, with one used triangle (leaf order) per vertex.
struct VertexSeeds {
    std::once_flag once;  ///< the kd-tree is built on first use (or in the constructor when seeding is on)
    std::vector<Point> points;
    std::vector<std::int32_t> leaf_triangle;  ///< a used triangle of the vertex, in BVH leaf order
    std::vector<Index> vertex;                ///< cloud point -> surface vertex id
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
        if (winding_.empty()) throw Error("SurfaceIndex: built with closest_only, no winding numbers");
        return detail::fast_winding_number(bvh_, winding_, p, options_.winding_beta);
    }
    /// Generalised winding number summed exactly over every used triangle (O(n); for checks).
    double winding_number_exact(const Point& p) const {
        if (winding_.empty()) throw Error("SurfaceIndex: built with closest_only, no winding numbers");
        return detail::fast_winding_number(bvh_, winding_, p, 0.0); }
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
        coherent_batch(in, threads, [&](std::size_t i, std::int32_t prev) {
            const std::int32_t leaf = closest_leaf(in[i], std::numeric_limits<double>::infinity(), prev);
            out[i] = result_of(in[i], leaf);
            return leaf;
        }, out.data());
    }
    /// Batch signed distances (out.size() == in.size()); threads = 0 uses options().threads.
    void signed_distances(std::span<const Point> in, std::span<double> out, int threads = 0) const {
        if (in.size() != out.size()) throw Error("SurfaceIndex::signed_distances: input and output sizes differ");
        coherent_batch(in, threads, [&](std::size_t i, std::int32_t prev) {
            const std::int32_t leaf = closest_leaf(in[i], std::numeric_limits<double>::infinity(), prev);
            const double d = result_of(in[i], leaf).distance;
            out[i] = inside(in[i]) ? -d : d;
            return leaf;
        }, out.data());
    }
    /// Batch unsigned distances bounded per point: out[i] = the distance to the surface when a triangle is
    /// closer than max_distance[i] (> 0), else +infinity (the search stops at the bound, so far points are
    /// cheap). Sizes must match; threads = 0 uses options().threads.
    void distances_within(std::span<const Point> in, std::span<const double> max_distance, std::span<double> out,
                          int threads = 0) const {
        if (in.size() != out.size() || in.size() != max_distance.size())
            throw Error("SurfaceIndex::distances_within: input and output sizes differ");
        coherent_batch(in, threads, [&](std::size_t i, std::int32_t prev) {
            const double b = max_distance[i];
            const std::int32_t leaf = b > 0 ? closest_leaf(in[i], b * b, prev) : -1;
            out[i] = leaf < 0 ? std::numeric_limits<double>::infinity() : result_of(in[i], leaf).distance;
            return leaf < 0 ? prev : leaf;
        }, out.data());
    }
    /// Batch winding numbers (out.size() == in.size()); threads = 0 uses options().threads.
    void winding_numbers(std::span<const Point> in, std::span<double> out, int threads = 0) const {
        if (in.size() != out.size()) throw Error("SurfaceIndex::winding_numbers: input and output sizes differ");
        coherent_batch(in, threads, [&](std::size_t i, std::int32_t) {
            out[i] = winding_number(in[i]);
            return std::int32_t{-1};
        }, out.data());
    }

    /// Unit normal of triangle t, outward after repair (zero for a degenerate triangle).
    const Eigen::Vector3d& triangle_normal(Index t) const { return normals_[check_triangle(t)]; }

    /// Nearest vertex of a used triangle (nanoflann kd-tree over those vertices, built on first call;
    /// thread-safe). Ties keep the one nanoflann finds first.
    Index nearest_vertex(const Point& p) const {
        const detail::VertexSeeds& s = seeds();
        return s.vertex[seed_of(s, p)];
    }

private:
    Index check_triangle(Index t) const {
        if (t < 0 || t >= surface_.num_triangles())
            throw Error("SurfaceIndex: triangle id " + std::to_string(t) + " out of range",
                        ErrorLocation{{}, -1, -1, t});
        return t;
    }

    const detail::VertexSeeds& seeds() const {
        std::call_once(seeds_->once, [this] {
            detail::VertexSeeds& s = *seeds_;
            s.tree = std::make_unique<detail::VertexSeeds::Tree>(3, s, nanoflann::KDTreeSingleIndexAdaptorParams(16));
        });
        return *seeds_;
    }
    static std::uint32_t seed_of(const detail::VertexSeeds& s, const Point& p) {
        std::uint32_t v = 0;
        double dv2 = 0;
        nanoflann::KNNResultSet<double, std::uint32_t> rs(1);
        rs.init(&v, &dv2);
        s.tree->findNeighbors(rs, p.data(), nanoflann::SearchParams());
        return v;
    }

    /// Leaf-ordered triangle closest to p among those closer than sqrt(bound2), or -1. The result is the
    /// minimum of (squared distance, leaf index), so it does not depend on the seed: `seed` (a leaf index or -1)
    /// only gives the search its first upper bound.
    std::int32_t closest_leaf(const Point& p, double bound2, std::int32_t seed) const {
        std::int32_t best = -1;
        double best2 = bound2;
        if (seed < 0 && options_.seed_with_nearest_vertex) {
            const detail::VertexSeeds& s = seeds();
            seed = s.leaf_triangle[seed_of(s, p)];
        }
        if (seed >= 0) {
            const auto& c = bvh_.corners[seed];
            const double d2 = detail::triangle_distance2(p, c[0], c[1], c[2]);
            if (d2 < best2) {
                best2 = d2;
                best = seed;
            }
        }
        // 4-wide traversal, nearest child first, float box distances. A float distance can exceed the exact
        // one by rounding (the query point is rounded to float, then a few float operations): boxes are pruned
        // against the bound inflated by slack_ (1e-6 of the coordinate magnitude, > 10x the rounding) and a
        // relative 1e-5, so no box holding a triangle within the bound is ever pruned.
        const double mag = std::max({box_mag_, std::abs(p[0]), std::abs(p[1]), std::abs(p[2])});
        // the squared float bound for an exact squared distance b2, widened by `slack` and a relative 1e-5
        auto inflated = [](double b2, double slack) {
            if (!(b2 < std::numeric_limits<double>::infinity())) return std::numeric_limits<float>::infinity();
            const double r = std::sqrt(b2) + slack;
            return static_cast<float>(r * r * (1 + 1e-5));
        };
        const double slack = 1e-6 * mag;
        // triangle packets: float distances err by < 2e-6 of the magnitude (triangle_packet.hpp); margin 1e-5
        const double tri_slack = 1e-5 * mag;
        auto inflate = [&](double b2) { return inflated(b2, slack); };
        auto inflate_tri = [&](double b2) { return inflated(b2, tri_slack); };
        float thr = inflate(best2);
        float tri_thr = inflate_tri(best2);
        const bool float_ok = mag < 1e18;  // beyond, float squares may overflow: every triangle exactly
        struct Entry {
            std::int32_t ref, count;  ///< count > 0: leaf range; 0: wide node
            float d2;
        };
        Entry stack[detail::bvh_max_stack * 3];
        int top = 0;
        const detail::BvhNode4* wide = bvh_.wide.data();
        const float px = static_cast<float>(p[0]), py = static_cast<float>(p[1]), pz = static_cast<float>(p[2]);
        stack[top++] = {0, 0, 0.0f};
        while (top > 0) {
            const Entry e = stack[--top];
            if (e.d2 > thr) continue;
            if (e.count > 0) {
                // float packet test first; every triangle it cannot rule out is evaluated exactly
                const detail::TriPacket4* pk = bvh_.packets.data() + e.ref;
                for (std::int32_t q = 0; q * 4 < e.count; ++q, ++pk) {
                    float fd2[4];
                    int lanes = pk->distance2(px, py, pz, tri_thr, fd2);
                    if (!float_ok) lanes = (1 << pk->lanes) - 1;
                    while (lanes) {
                        const int k = std::countr_zero(static_cast<unsigned>(lanes));
                        lanes &= lanes - 1;
                        if (float_ok && fd2[k] > tri_thr) continue;  // the bound improved since the test
                        const std::int32_t j = pk->first + k;
                        const auto& c = bvh_.corners[j];
                        const double d2 = detail::triangle_distance2(p, c[0], c[1], c[2]);
                        if (d2 < best2 || (d2 == best2 && j < best)) {
                            if (d2 < best2) {
                                thr = inflate(d2);
                                tri_thr = inflate_tri(d2);
                            }
                            best2 = d2;
                            best = j;
                        }
                    }
                }
                continue;
            }
            const detail::BvhNode4& nd = wide[e.ref];
            float d2[4];
            int mask = nd.distance2(px, py, pz, thr, d2);
            // the children within the bound go on the stack sorted, farthest first (the nearest is popped next)
            const int base = top;
            while (mask) {
                const int k = std::countr_zero(static_cast<unsigned>(mask));
                mask &= mask - 1;
                const Entry x{nd.child[k], nd.count[k], d2[k]};
                int i = top++;
                while (i > base && stack[i - 1].d2 < x.d2) {
                    stack[i] = stack[i - 1];
                    --i;
                }
                stack[i] = x;
            }
        }
        return best;
    }

    ClosestPoint result_of(const Point& p, std::int32_t leaf) const {
        if (leaf < 0) return ClosestPoint{};
        const auto& c = bvh_.corners[leaf];
        ClosestPoint r = closest_point_on_triangle(p, c[0], c[1], c[2]);
        r.triangle = bvh_.order[leaf];
        return r;
    }

    // One query: the previous answer of this thread on this index is the search's first bound (consecutive
    // queries of a thread are mostly near each other: a vertex and its trial positions, a quad's samples); the
    // result does not depend on it (closest_leaf returns the minimum of (squared distance, leaf)).
    ClosestPoint closest_within(const Point& p, double bound2) const {
        thread_local const SurfaceIndex* last_index = nullptr;
        thread_local std::int32_t last_leaf = -1;
        const std::int32_t seed =
            last_index == this && last_leaf >= 0 && static_cast<std::size_t>(last_leaf) < bvh_.corners.size() ? last_leaf : -1;
        const std::int32_t leaf = closest_leaf(p, bound2, seed);
        if (leaf >= 0) {
            last_index = this;
            last_leaf = leaf;
        }
        return result_of(p, leaf);
    }

    /// Runs body(i, previous_leaf) for every point, visiting large batches in Morton order of the points so that
    /// consecutive queries are close (cache reuse, and the previous answer is a tight starting bound).
    /// body returns the leaf it found (or -1). in[i] and out[i] are prefetched a few queries ahead (the Morton
    /// order visits them out of index order).
    template <class Body, class Out>
    void coherent_batch(std::span<const Point> in, int threads, Body&& body, Out* out) const {
        const std::size_t n = in.size();
        const int t = threads != 0 ? threads : options_.threads;
        if (n < 4096) {
            parallel_blocks(n, t, [&](std::size_t lo, std::size_t hi, int) {
                std::int32_t prev = -1;
                for (std::size_t i = lo; i < hi; ++i) prev = body(i, prev);
            }, 256);
            return;
        }
        std::vector<std::uint64_t> key(n);
        const Point lo = box_.lo;
        const Vec3 ext = (box_.hi - box_.lo).cwiseMax(Vec3::Constant(1e-300));
        parallel_for(n, t, [&](std::size_t i) {
            std::uint64_t code = 0;
            std::uint32_t c[3];
            for (int k = 0; k < 3; ++k) {
                const double r = (in[i][k] - lo[k]) / ext[k];
                c[k] = static_cast<std::uint32_t>(std::clamp(r, 0.0, 1.0) * 1023.0);
            }
            for (int b = 9; b >= 0; --b)
                code = (code << 3) | (((c[0] >> b) & 1u) << 2) | (((c[1] >> b) & 1u) << 1) | ((c[2] >> b) & 1u);
            key[i] = (code << 32) | static_cast<std::uint64_t>(i);
        });
        // stable LSD radix sort on the 30-bit code (bits 32..61): keys stay in index order within a code
        std::vector<std::uint64_t> tmp(n);
        for (int shift = 32; shift < 62; shift += 8) {
            std::array<std::size_t, 257> count{};
            for (const std::uint64_t k : key) ++count[((k >> shift) & 255u) + 1];
            for (int d = 0; d < 256; ++d) count[d + 1] += count[d];
            for (const std::uint64_t k : key) tmp[count[(k >> shift) & 255u]++] = k;
            key.swap(tmp);
        }
        parallel_blocks(n, t, [&](std::size_t b, std::size_t e, int) {
            std::int32_t prev = -1;
            for (std::size_t k = b; k < e; ++k) {
                if (k + 8 < e) {
                    const std::size_t ahead = static_cast<std::size_t>(key[k + 8] & 0xffffffffu);
#if defined(__GNUC__) || defined(__clang__)
                    __builtin_prefetch(in.data() + ahead);
                    __builtin_prefetch(out + ahead, 1);
#endif
                }
                prev = body(static_cast<std::size_t>(key[k] & 0xffffffffu), prev);
            }
        }, 256);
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
            // duplicates: bucket the used triangles by their smallest vertex, compare the other two in the bucket
            std::vector<Index> start(static_cast<std::size_t>(nv) + 1, 0);
            auto sorted = [&](Index t) {
                Tri s = surface_.triangles[t];
                if (s[0] > s[1]) std::swap(s[0], s[1]);
                if (s[1] > s[2]) std::swap(s[1], s[2]);
                if (s[0] > s[1]) std::swap(s[0], s[1]);
                return s;
            };
            for (Index t = 0; t < nt; ++t)
                if (used_[t]) ++start[sorted(t)[0] + 1];
            for (Index v = 0; v < nv; ++v) start[v + 1] += start[v];
            std::vector<Index> fill(start.begin(), start.end() - 1), bucket(static_cast<std::size_t>(start[nv]));
            for (Index t = 0; t < nt; ++t)
                if (used_[t]) bucket[fill[sorted(t)[0]]++] = t;  // ascending t within a bucket
            for (Index v = 0; v < nv; ++v)
                for (Index i = start[v]; i < start[v + 1]; ++i) {
                    const Tri a = sorted(bucket[i]);
                    for (Index j = start[v]; j < i; ++j) {
                        const Tri b = sorted(bucket[j]);
                        if (used_[bucket[j]] && a[1] == b[1] && a[2] == b[2]) {
                            used_[bucket[i]] = 0;  // keep the first (lowest id) of equal triangles
                            ++report_.duplicate_triangles;
                            break;
                        }
                    }
                }
        }
        report_.used_triangles = nt - report_.degenerate_triangles - report_.duplicate_triangles;

        if (!options_.closest_only) repair_orientation(surface_, used_, report_, options_.repair_orientation, options_.threads);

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
        bvh_.build(surface_.points, surface_.triangles, ids, options_.threads);
        box_mag_ = std::max(box_.lo.cwiseAbs().maxCoeff(), box_.hi.cwiseAbs().maxCoeff());
        if (!options_.closest_only) winding_ = detail::build_winding_nodes(bvh_, options_.threads);

        // nearest-vertex cloud (its kd-tree is built on first use)
        auto seeds = std::make_shared<detail::VertexSeeds>();
        std::vector<std::int32_t> first(static_cast<std::size_t>(nv), -1);
        for (std::size_t j = 0; j < bvh_.order.size(); ++j)
            for (const Index v : surface_.triangles[bvh_.order[j]])
                if (first[v] < 0) first[v] = static_cast<std::int32_t>(j);
        for (Index v = 0; v < nv; ++v)
            if (first[v] >= 0) {
                seeds->points.push_back(surface_.points[v]);
                seeds->leaf_triangle.push_back(first[v]);
                seeds->vertex.push_back(v);
            }
        seeds_ = std::move(seeds);
        if (options_.seed_with_nearest_vertex) this->seeds();
    }

    SurfaceMesh surface_;
    SurfaceIndexOptions options_;
    SurfaceReport report_;
    Box box_;
    double box_mag_ = 0;  ///< largest absolute coordinate of the surface (scale of float rounding)
    std::vector<std::uint8_t> used_;
    std::vector<Vec3> normals_;
    detail::TriangleBvh bvh_;
    std::vector<detail::WindingNode> winding_;
    std::shared_ptr<detail::VertexSeeds> seeds_;
};

HEXGEN_NAMESPACE_END
