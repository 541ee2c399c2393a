// hexgen/tree/tree.hpp
// Tree<Policy>: an adaptive forest of parallelepiped roots (octree for CubeCell, rhombic-dodecahedral tree for
// RhombicCell) refined 1:8 affinely, with exact integer vertex keys, point location, neighbours across roots,
// refinement by criteria and 2:1 balance.
//
// Storage is a linear tree: the leaves only, as a sorted array of TreeCell {morton, root, level} (16 bytes per
// leaf), ordered by (root, Morton code of the anchor), so leaf iteration is cache-friendly Z-order. Inside a root,
// local integer coordinates run over [0, 2^depth]^3 (depth = 21); a cell of level l has edge 2^(depth-l).
// The global lattice key of a local point k of root r is  corner_r * 2^depth + axes_r * k  (exact, DESIGN.md §2).
//
// Usage:
//   hexgen::Tree<hexgen::CubeCell> tree(hexgen::CubeCell(surface.bounding_box()), {.max_level = 8});
//   tree.refine(hexgen::error_function(index, {.tolerance = 0.02}));
//   tree.balance();                       // strong (vertex) 2:1
//   hexgen::LeafMesh leaves = tree.leaf_mesh();
//
// Balance (Connect kind): two leaves are neighbours of kind Face / Edge / Vertex when they share a 2D / 1D / 0D
// piece of boundary. balance(kind) refines until neighbours of that kind differ by at most one level. It uses
// the equivalent condition "every cell that is split has all its same-level neighbour cells (colleagues)
// present in the tree", processed once from the finest level to the coarsest: linear in the number of leaves.
// Colleagues across roots are found through the shared root corners: the uniform refinement of a conforming
// root tessellation is conforming, so touching same-level cells share a vertex.
//
// Sampled refinement: for a SampledCriterion (error_function, near_surface, thin_feature, any_of / all_of of
// them) refine() evaluates the distance samples itself: |f| at every candidate's centre, then the 27-point
// stencil of the candidates the criterion asks for (ErrorFunction: inside its band), each distinct lattice key
// once per refine() (a parent's 27 points are its children's corners) and each level's new points as one
// batch (SurfaceIndex::closest_points / signed_distances, fixed chunks on TreeOptions::threads, so the result
// is the same on any thread count). last_refine_stats() reports the query counts.
//
// Resource guards: TreeOptions::max_cells (throws hexgen::Error "cell budget of N exceeded ..." before growing
// past it) and TreeOptions::progress (cancel / progress callback, stages "tree.refine" and "tree.balance").
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

#include "../core/detail/u64_key_map.hpp"
#include "../core/error.hpp"
#include "../core/hex_mesh.hpp"
#include "../core/hex_topology.hpp"
#include "../core/parallel.hpp"
#include "../core/progress.hpp"
#include "../core/types.hpp"
#include "cell_policy.hpp"
#include "cell_view.hpp"
#include "detail/field_batch.hpp"
#include "detail/morton.hpp"
#include "leaf_mesh.hpp"

HEXGEN_NAMESPACE_BEGIN

/// Balance / neighbour kind (p4est's face, edge, corner balance).
enum class Connect { Face, Edge, Vertex };

/// Options of a Tree.
struct TreeOptions {
    int max_level = 10;                  ///< deepest level refine() and balance() may create (<= Tree::depth); default 10
    std::size_t max_cells = 20'000'000;  ///< leaf budget: growing past it throws hexgen::Error; default 2e7
    Progress progress{};                 ///< progress / cancel callback; default none
    int threads = 0;                     ///< threads for criterion evaluation (<= 0: all hardware threads)
};

/// Counters of one Tree::refine call.
struct RefineStats {
    std::size_t evaluated = 0;         ///< criterion evaluations (candidates below max_level)
    std::size_t sampled = 0;           ///< cells given the 27-point stencil values
    std::size_t unsigned_queries = 0;  ///< unsigned distance queries the tree made (cell centres)
    std::size_t signed_queries = 0;    ///< signed distance queries the tree made (new stencil points)
    std::size_t sign_queries = 0;      ///< sign-only queries (stencil points whose |f| was already known)
    std::size_t cache_hits = 0;        ///< stencil points whose signed value was already known
};

/// One leaf of the linear tree: root index, level, Morton code of its anchor (local corner 0) at full depth.
struct TreeCell {
    std::uint64_t morton = 0;
    std::int32_t root = 0;
    std::int8_t level = 0;
};

template <class Policy>
class Tree {
    static_assert(CellPolicy<Policy>,
                  "hexgen::Tree<P>: P must model hexgen::CellPolicy (tree/cell_policy.hpp): const members "
                  "roots() -> span<const RootCell>, origin() -> Point, unit() -> double, locate_root(Point) -> int32");

public:
    static constexpr int depth = 21;                          ///< local coordinates are 21-bit integers
    static constexpr std::int64_t extent = std::int64_t{1} << depth;  ///< local edge of a root

    using Local = std::array<std::int64_t, 3>;

    explicit Tree(Policy policy, TreeOptions options = {}) : policy_(std::move(policy)), options_(options) {
        if (options_.max_level < 0 || options_.max_level > depth)
            throw Error("TreeOptions::max_level must be in [0, " + std::to_string(depth) + "], got " +
                        std::to_string(options_.max_level));
        const std::span<const RootCell> roots = policy_.roots();
        if (roots.empty()) throw Error("cell policy produced no root cell");
        if (roots.size() > options_.max_cells)
            throw Error("cell budget of " + std::to_string(options_.max_cells) + " exceeded by the " +
                        std::to_string(roots.size()) + " root cells");
        frames_.reserve(roots.size());
        for (const RootCell& rc : roots) frames_.push_back(make_frame(rc));
        build_root_adjacency();
        cells_.resize(roots.size());
        root_begin_.resize(roots.size() + 1);
        for (std::size_t r = 0; r < roots.size(); ++r) {
            cells_[r] = TreeCell{0, static_cast<std::int32_t>(r), 0};
            root_begin_[r] = r;
        }
        root_begin_[roots.size()] = roots.size();
    }

    const Policy& policy() const { return policy_; }
    const TreeOptions& options() const { return options_; }
    /// Changes TreeOptions::max_level (e.g. to refine further step by step); existing leaves are kept.
    void set_max_level(int level) {
        if (level < 0 || level > depth)
            throw Error("max_level must be in [0, " + std::to_string(depth) + "], got " + std::to_string(level));
        options_.max_level = level;
    }
    std::size_t num_leaves() const { return cells_.size(); }
    std::size_t num_roots() const { return frames_.size(); }
    /// Deepest level present.
    int max_level() const { return max_level_; }
    /// Bytes of tree state per leaf (the leaf array; root frames are per root).
    static constexpr std::size_t bytes_per_leaf() { return sizeof(TreeCell); }
    /// The leaves in (root, Morton) order; a leaf handle is an index into this array.
    std::span<const TreeCell> leaves() const { return cells_; }
    const TreeCell& cell(std::int32_t h) const { return cells_[h]; }

    // ---- cell geometry -------------------------------------------------------------------------------------
    static std::int64_t edge(int level) { return extent >> level; }
    static Local anchor(const TreeCell& c) {
        Local a;
        detail::morton_decode(c.morton, a[0], a[1], a[2]);
        return a;
    }
    static TreeCell make_cell(std::int32_t root, int level, const Local& a) {
        return TreeCell{detail::morton_encode(static_cast<std::uint64_t>(a[0]), static_cast<std::uint64_t>(a[1]),
                                              static_cast<std::uint64_t>(a[2])),
                        root, static_cast<std::int8_t>(level)};
    }
    /// Parent of a cell (level > 0).
    static TreeCell parent(const TreeCell& c) {
        HEXGEN_ASSERT(c.level > 0, "root has no parent");
        const int shift = 3 * (depth - c.level + 1);
        return TreeCell{(c.morton >> shift) << shift, c.root, static_cast<std::int8_t>(c.level - 1)};
    }
    /// Child i (0..7, Morton order: bit 0 = +x, bit 1 = +y, bit 2 = +z) of a cell.
    static TreeCell child(const TreeCell& c, int i) {
        HEXGEN_ASSERT(c.level < depth, "cell at maximum depth");
        return TreeCell{c.morton | (static_cast<std::uint64_t>(i) << (3 * (depth - c.level - 1))), c.root,
                        static_cast<std::int8_t>(c.level + 1)};
    }
    /// Unique code of a cell inside its root: level marker bit above the anchor bits.
    static std::uint64_t node_code(const TreeCell& c) {
        return (std::uint64_t{1} << (3 * c.level)) | (c.morton >> (3 * (depth - c.level)));
    }

    /// Global lattice key (at full depth) of local point k of root r.
    IVec3 global_key(std::int32_t r, const Local& k) const {
        const Frame& f = frames_[r];
        IVec3 g;
        for (int i = 0; i < 3; ++i)
            g[i] = f.corner[i] * extent + f.axes[0][i] * k[0] + f.axes[1][i] * k[1] + f.axes[2][i] * k[2];
        return g;
    }
    /// Local coordinates in root r of global key g (full depth), if g is a point of r's grid inside the closed root.
    bool to_local(std::int32_t r, const IVec3& g, Local& k) const {
        const Frame& f = frames_[r];
        IVec3 v;
        for (int i = 0; i < 3; ++i) v[i] = g[i] - f.corner[i] * extent;
        for (int i = 0; i < 3; ++i) {
            const std::int64_t s = f.adj[i][0] * v[0] + f.adj[i][1] * v[1] + f.adj[i][2] * v[2];
            if (s % f.det != 0) return false;
            k[i] = s / f.det;
            if (k[i] < 0 || k[i] > extent) return false;
        }
        return true;
    }
    /// World position of local point k of root r.
    Point world(std::int32_t r, const Local& k) const {
        const IVec3 g = global_key(r, k);
        const double s = policy_.unit() / static_cast<double>(extent);
        return policy_.origin() + s * Point(static_cast<double>(g[0]), static_cast<double>(g[1]), static_cast<double>(g[2]));
    }
    /// The 8 corners of a cell in VTK order, as local coordinates.
    static std::array<Local, 8> local_corners(const TreeCell& c) {
        const Local a = anchor(c);
        const std::int64_t e = edge(c.level);
        std::array<Local, 8> k;
        for (int i = 0; i < 8; ++i)
            for (int d = 0; d < 3; ++d) k[i][d] = a[d] + e * hex_topology::corner_coords[i][d];
        return k;
    }
    /// World corners (VTK order) of any cell.
    std::array<Point, 8> corners(const TreeCell& c) const {
        const auto k = local_corners(c);
        std::array<Point, 8> p;
        for (int i = 0; i < 8; ++i) p[i] = world(c.root, k[i]);
        return p;
    }
    std::array<Point, 8> corners(std::int32_t h) const { return corners(cells_[h]); }
    /// Global keys (full depth) of the corners of a cell.
    std::array<IVec3, 8> corner_keys(const TreeCell& c) const {
        const auto k = local_corners(c);
        std::array<IVec3, 8> g;
        for (int i = 0; i < 8; ++i) g[i] = global_key(c.root, k[i]);
        return g;
    }
    /// What a criterion sees of a cell.
    CellView view(const TreeCell& c) const {
        CellView v;
        v.corners = corners(c);
        v.level = c.level;
        v.root = c.root;
        const auto& p = v.corners;
        v.size = ((p[1] - p[0]).norm() + (p[3] - p[0]).norm() + (p[4] - p[0]).norm()) / 3.0;
        v.diagonal = std::max(std::max((p[6] - p[0]).norm(), (p[7] - p[1]).norm()),
                              std::max((p[4] - p[2]).norm(), (p[5] - p[3]).norm()));
        v.center = 0.5 * (p[0] + p[6]);
        return v;
    }
    CellView view(std::int32_t h) const { return view(cells_[h]); }

    // ---- point location ------------------------------------------------------------------------------------
    /// Leaf of root r containing local point k (k inside [0, extent)^3).
    std::int32_t locate_local(std::int32_t r, const Local& k) const {
        const std::uint64_t m = detail::morton_encode(static_cast<std::uint64_t>(k[0]), static_cast<std::uint64_t>(k[1]),
                                                      static_cast<std::uint64_t>(k[2]));
        auto first = cells_.begin() + static_cast<std::ptrdiff_t>(root_begin_[r]);
        auto last = cells_.begin() + static_cast<std::ptrdiff_t>(root_begin_[r + 1]);
        auto it = std::upper_bound(first, last, m, [](std::uint64_t v, const TreeCell& c) { return v < c.morton; });
        HEXGEN_ASSERT(it != first, "root segment does not start at morton 0");
        return static_cast<std::int32_t>((it - cells_.begin()) - 1);
    }
    /// Leaf containing a world point, -1 if the point is outside every root.
    std::int32_t locate(const Point& x) const {
        const std::int32_t r = policy_.locate_root(x);
        if (r < 0 || r >= static_cast<std::int32_t>(frames_.size())) return -1;
        const Frame& f = frames_[r];
        const Eigen::Vector3d y = (x - policy_.origin()) / policy_.unit() -
                                  Eigen::Vector3d(double(f.corner[0]), double(f.corner[1]), double(f.corner[2]));
        const Eigen::Vector3d l = f.inverse * y;
        Local k;
        for (int d = 0; d < 3; ++d) {
            double v = std::floor(l[d] * static_cast<double>(extent));
            k[d] = std::clamp<std::int64_t>(static_cast<std::int64_t>(v), 0, extent - 1);
        }
        return locate_local(r, k);
    }

    // ---- neighbours ----------------------------------------------------------------------------------------
    /// Calls f(TreeCell) for every cell of c's level, in c's root or another, that shares a face / an edge /
    /// a vertex (kind) with c in the uniform refinement at that level. Cells may be reported more than once.
    template <class F>
    void for_each_colleague(const TreeCell& c, Connect kind, F&& f) const {
        const Local a = anchor(c);
        const std::int64_t e = edge(c.level);
        const int max_nonzero = kind == Connect::Face ? 1 : kind == Connect::Edge ? 2 : 3;
        for (int dz = -1; dz <= 1; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    const int nz = (dx != 0) + (dy != 0) + (dz != 0);
                    if (nz == 0 || nz > max_nonzero) continue;
                    const Local b{a[0] + dx * e, a[1] + dy * e, a[2] + dz * e};
                    if (b[0] < 0 || b[1] < 0 || b[2] < 0 || b[0] >= extent || b[1] >= extent || b[2] >= extent) continue;
                    f(make_cell(c.root, c.level, b));
                }
        const bool on_boundary = a[0] == 0 || a[1] == 0 || a[2] == 0 || a[0] + e == extent || a[1] + e == extent ||
                                 a[2] + e == extent;
        if (!on_boundary) return;
        const auto& adjacent = root_adjacent(c.root);
        if (adjacent.empty()) return;
        const auto lk = local_corners(c);
        std::array<IVec3, 8> ck;
        bool have_ck = false;
        const int need = kind == Connect::Face ? 4 : kind == Connect::Edge ? 2 : 1;
        for (int i = 0; i < 8; ++i) {
            const Local& x = lk[i];
            const bool xb = x[0] == 0 || x[1] == 0 || x[2] == 0 || x[0] == extent || x[1] == extent || x[2] == extent;
            if (!xb) continue;
            const IVec3 g = global_key(c.root, x);
            for (std::int32_t r2 : adjacent) {
                Local k2;
                if (!to_local(r2, g, k2)) continue;
                for (int j = 0; j < 8; ++j) {
                    const Local b{k2[0] - e * ((j >> 0) & 1), k2[1] - e * ((j >> 1) & 1), k2[2] - e * ((j >> 2) & 1)};
                    if (b[0] < 0 || b[1] < 0 || b[2] < 0 || b[0] >= extent || b[1] >= extent || b[2] >= extent) continue;
                    const TreeCell n = make_cell(r2, c.level, b);
                    if (need > 1) {
                        if (!have_ck) {
                            for (int q = 0; q < 8; ++q) ck[q] = global_key(c.root, lk[q]);
                            have_ck = true;
                        }
                        const auto nk = corner_keys(n);
                        int shared = 0;
                        for (const auto& p : nk)
                            for (const auto& q : ck) shared += (p == q);
                        if (shared < need) continue;
                    }
                    f(n);
                }
            }
        }
    }

    /// Number of corners of cell `small` lying in the closed cell `big` (exact).
    int corners_on(const TreeCell& small, const TreeCell& big) const {
        const auto sk = corner_keys(small);
        const Local a = anchor(big);
        const std::int64_t e = edge(big.level);
        int n = 0;
        for (const IVec3& g : sk) {
            Local k;
            if (!to_local(big.root, g, k)) continue;
            if (k[0] >= a[0] && k[0] <= a[0] + e && k[1] >= a[1] && k[1] <= a[1] + e && k[2] >= a[2] && k[2] <= a[2] + e)
                ++n;
        }
        return n;
    }

    /// Leaves sharing a face / edge / vertex (kind) with leaf h (sorted handles, h excluded).
    void neighbours(std::int32_t h, Connect kind, std::vector<std::int32_t>& out) const {
        out.clear();
        const TreeCell c = cells_[h];
        const int need = kind == Connect::Face ? 4 : kind == Connect::Edge ? 2 : 1;
        for_each_colleague(c, kind, [&](const TreeCell& col) {
            const Local b = anchor(col);
            const std::int32_t j = locate_local(col.root, b);
            if (cells_[j].level <= c.level) {
                out.push_back(j);
                return;
            }
            // the colleague is subdivided: its leaves that touch c
            const std::uint64_t lo = col.morton, hi = col.morton + (std::uint64_t{1} << (3 * (depth - col.level)));
            for (std::size_t q = static_cast<std::size_t>(j);
                 q < root_begin_[col.root + 1] && cells_[q].morton < hi && cells_[q].morton >= lo; ++q)
                if (corners_on(cells_[q], c) >= need) out.push_back(static_cast<std::int32_t>(q));
        });
        std::sort(out.begin(), out.end());
        out.erase(std::unique(out.begin(), out.end()), out.end());
        out.erase(std::remove(out.begin(), out.end(), h), out.end());
    }

    // ---- refinement ----------------------------------------------------------------------------------------
    /// Splits the given leaves 1:8 (handles into leaves(); duplicates allowed). Handles are invalid afterwards.
    /// Leaves already at TreeOptions::max_level are split as well if below Tree::depth (explicit request).
    void split_leaves(std::span<const std::int32_t> leaf_handles) {
        std::vector<std::uint8_t> mark(cells_.size(), 0);
        for (std::int32_t h : leaf_handles) {
            if (h < 0 || static_cast<std::size_t>(h) >= cells_.size())
                throw Error("split_leaves: leaf handle " + std::to_string(h) + " out of range (tree has " +
                                std::to_string(cells_.size()) + " leaves)",
                            ErrorLocation{"", -1, -1, h});
            if (cells_[h].level >= depth)
                throw Error("split_leaves: leaf at maximum depth " + std::to_string(depth), ErrorLocation{"", -1, -1, h});
            mark[h] = 1;
        }
        split_marked(mark, nullptr);
    }

    /// Refines with a criterion until no leaf below TreeOptions::max_level satisfies it. Level by level: the
    /// criterion is evaluated on the current candidates in parallel (TreeOptions::threads, deterministic),
    /// the marked ones split, and their children become the next candidates. Returns the number of splits.
    ///
    /// A SampledCriterion (cell_view.hpp; ErrorFunction, NearSurface, ThinFeature, any_of / all_of of them) gets
    /// its distance values from the tree: per level, |f(centre)| of every candidate, then the 27 stencil values
    /// of the candidates whose needs_samples() is true, each distinct lattice point evaluated once per refine()
    /// (a parent's 27 points are its children's corners) and each level's new points as one batch of the
    /// field (detail/field_batch.hpp: SurfaceIndex::closest_points / signed_distances on TreeOptions::threads).
    /// Results do not depend on the thread count. last_refine_stats() counts the queries.
    template <class C>
        requires Criterion<C>
    std::size_t refine(const C& criterion) {
        stats_ = RefineStats{};
        if constexpr (SampledCriterion<C>) {
            if (criterion.sample_source() != nullptr) return refine_sampled(criterion, *criterion.sample_source());
        }
        return refine_levels([&](std::span<const std::int32_t> cand, std::vector<std::uint8_t>& m) {
            parallel_for(cand.size(), options_.threads, [&](std::size_t i) {
                const TreeCell& c = cells_[cand[i]];
                if (c.level >= options_.max_level) return;
                m[i] = criterion(view(c)) ? 1 : 0;
            }, 64);
            for (std::size_t i = 0; i < cand.size(); ++i) stats_.evaluated += cells_[cand[i]].level < options_.max_level;
        });
    }

    /// Counters of the last refine() (distance queries are the tree's own, for sampled criteria).
    const RefineStats& last_refine_stats() const { return stats_; }

private:
    /// The level loop of refine(): mark(candidates, marks) fills marks (1 = split) for the current candidates.
    template <class Mark>
    std::size_t refine_levels(Mark&& mark) {
        std::vector<std::int32_t> cand(cells_.size());
        for (std::size_t i = 0; i < cand.size(); ++i) cand[i] = static_cast<std::int32_t>(i);
        std::size_t splits = 0;
        options_.progress.report("tree.refine", 0.0);
        while (!cand.empty()) {
            std::vector<std::uint8_t> m(cand.size(), 0);
            mark(std::span<const std::int32_t>(cand), m);
            std::vector<std::uint8_t> split_mark(cells_.size(), 0);
            std::size_t count = 0;
            for (std::size_t i = 0; i < cand.size(); ++i)
                if (m[i]) {
                    split_mark[cand[i]] = 1;
                    ++count;
                }
            if (count == 0) break;
            splits += count;
            split_marked(split_mark, &cand);
            options_.progress.report("tree.refine", std::min(1.0, double(max_level_) / std::max(1, options_.max_level)));
        }
        options_.progress.report("tree.refine", 1.0);
        return splits;
    }

    /// refine() for a SampledCriterion: cached, batched distance samples (see refine()).
    template <class C, class Field>
    std::size_t refine_sampled(const C& criterion, const Field& field) {
        const void* source = static_cast<const void*>(&field);
        // value cache by exact global key; state: 0 unknown, 1 |f| known, 2 f known, 3/4 queued for 1/2
        detail::KeyIndex keys(std::size_t{1} << 14);
        constexpr bool unit = unit_gradient_field<Field>::value;
        std::vector<double> val, gnorm, gtmp;  // gnorm: |grad f| (fields without unit gradient only)
        std::vector<std::uint8_t> state;
        auto slot_of = [&](std::int32_t root, const Local& k) {
            bool inserted = false;
            const std::int32_t s = keys.find_or_insert(global_key(root, k), static_cast<std::int32_t>(val.size()), inserted);
            if (inserted) {
                val.push_back(0.0);
                state.push_back(0);
                if constexpr (!unit) gnorm.push_back(1.0);
            }
            return s;
        };
        std::vector<Point> pts, sign_pts;
        std::vector<std::int32_t> ids, sign_ids, centre, stencil, first;
        std::vector<double> tmp;
        std::vector<std::uint8_t> need;
        const int threads = options_.threads;
        return refine_levels([&](std::span<const std::int32_t> cand, std::vector<std::uint8_t>& m) {
            const std::size_t n = cand.size();
            // 1. |f| at the centres
            centre.assign(n, -1);
            pts.clear();
            ids.clear();
            for (std::size_t i = 0; i < n; ++i) {
                const TreeCell& c = cells_[cand[i]];
                if (c.level >= options_.max_level) continue;
                const Local a = anchor(c);
                const std::int64_t h = edge(c.level) / 2;
                const Local k{a[0] + h, a[1] + h, a[2] + h};
                const std::int32_t s = slot_of(c.root, k);
                centre[i] = s;
                if (state[s] == 0) {
                    state[s] = 3;
                    ids.push_back(s);
                    pts.push_back(world(c.root, k));
                }
            }
            tmp.resize(pts.size());
            detail::batch_unsigned(field, std::span<const Point>(pts), std::span<double>(tmp), threads);
            for (std::size_t j = 0; j < ids.size(); ++j) {
                val[ids[j]] = tmp[j];
                state[ids[j]] = 1;
            }
            stats_.unsigned_queries += pts.size();
            // 2. which cells need the 27-point stencil
            need.assign(n, 0);
            parallel_for(n, threads, [&](std::size_t i) {
                if (centre[i] < 0) return;
                need[i] = criterion.needs_samples(view(cells_[cand[i]]), std::abs(val[centre[i]])) ? 1 : 0;
            }, 256);
            // 3. the stencil slots; new points queued for a signed query, known |f| for the sign only
            first.assign(n, -1);
            stencil.clear();
            pts.clear();
            ids.clear();
            sign_pts.clear();
            sign_ids.clear();
            for (std::size_t i = 0; i < n; ++i) {
                if (!need[i]) continue;
                const TreeCell& c = cells_[cand[i]];
                const Local a = anchor(c);
                const std::int64_t h = edge(c.level) / 2;
                first[i] = static_cast<std::int32_t>(stencil.size());
                for (int kz = 0; kz < 3; ++kz)
                    for (int ky = 0; ky < 3; ++ky)
                        for (int kx = 0; kx < 3; ++kx) {
                            const Local k{a[0] + kx * h, a[1] + ky * h, a[2] + kz * h};
                            const std::int32_t s = slot_of(c.root, k);
                            stencil.push_back(s);
                            if (state[s] == 0) {
                                state[s] = 4;
                                ids.push_back(s);
                                pts.push_back(world(c.root, k));
                            } else if (state[s] == 1) {
                                state[s] = 4;
                                sign_ids.push_back(s);
                                sign_pts.push_back(world(c.root, k));
                            } else {
                                ++stats_.cache_hits;
                            }
                        }
                ++stats_.sampled;
            }
            if constexpr (!unit) {
                // the gradient norm is needed too: points with a known |f| are queried again, with gradient
                for (std::size_t j = 0; j < sign_ids.size(); ++j) {
                    ids.push_back(sign_ids[j]);
                    pts.push_back(sign_pts[j]);
                }
                sign_ids.clear();
                sign_pts.clear();
            }
            tmp.resize(pts.size());
            if constexpr (unit) {
                detail::batch_signed(field, std::span<const Point>(pts), std::span<double>(tmp), threads);
            } else {
                gtmp.resize(pts.size());
                detail::batch_signed_gradient(field, std::span<const Point>(pts), std::span<double>(tmp),
                                              std::span<double>(gtmp), threads);
                for (std::size_t j = 0; j < ids.size(); ++j) gnorm[ids[j]] = gtmp[j];
            }
            for (std::size_t j = 0; j < ids.size(); ++j) {
                val[ids[j]] = tmp[j];
                state[ids[j]] = 2;
            }
            tmp.resize(sign_ids.size());
            for (std::size_t j = 0; j < sign_ids.size(); ++j) tmp[j] = val[sign_ids[j]];
            detail::batch_sign(field, std::span<const Point>(sign_pts), std::span<double>(tmp), threads);
            for (std::size_t j = 0; j < sign_ids.size(); ++j) {
                val[sign_ids[j]] = tmp[j];
                state[sign_ids[j]] = 2;
            }
            stats_.signed_queries += pts.size();
            stats_.sign_queries += sign_pts.size();
            // 4. the decisions
            parallel_for(n, threads, [&](std::size_t i) {
                if (centre[i] < 0) return;
                CellSamples s;
                s.field = source;
                s.centre = std::abs(val[centre[i]]);
                if (need[i]) {
                    s.full = true;
                    for (int q = 0; q < 27; ++q) {
                        const std::int32_t k = stencil[first[i] + q];
                        s.value[q] = val[k];
                        s.grad_norm[q] = unit ? 1.0 : gnorm[k];
                    }
                }
                m[i] = criterion(view(cells_[cand[i]]), s) ? 1 : 0;
            }, 64);
            for (std::size_t i = 0; i < n; ++i) stats_.evaluated += centre[i] >= 0;
        });
    }

public:

    /// Splits every leaf until all leaves are at least at `level` (<= max_level).
    void refine_uniform(int level) {
        level = std::min(level, options_.max_level);
        refine([level](const CellView& v) { return v.level < level; });
    }

    // ---- balance -------------------------------------------------------------------------------------------
    /// Refines until neighbours of the given kind differ by at most one level (strong 2:1 by default).
    /// Linear in the number of leaves: one pass over the split cells from the finest level to the coarsest.
    /// It only splits leaves coarser than a neighbour, so it never creates a level deeper than max_level().
    void balance(Connect kind = Connect::Vertex) {
        options_.progress.report("tree.balance", 0.0);
        // room for the leaves, their ancestors (~n/7) and the growth of a typical balance, without rehashing
        detail::NodeSet set(cells_.size() + cells_.size() / 2 + 16, 3 * max_level_ + 1, frames_.size());
        std::vector<std::vector<TreeCell>> internal(depth + 1);
        build_node_set(set, internal);
        std::size_t leaves = cells_.size();
        std::vector<std::uint8_t> split_old(cells_.size(), 0);  // original leaves that got split
        bool changed = false;
        auto present = [&](const TreeCell& c) { return set.state(c.root, node_code(c)) != detail::NodeSet::empty; };
        auto split = [&](const TreeCell& c) {
            leaves += 7;
            if (leaves > options_.max_cells)
                throw Error("cell budget of " + std::to_string(options_.max_cells) +
                            " exceeded while balancing the tree (raise TreeOptions::max_cells or lower the levels)");
            set.set(c.root, node_code(c), detail::NodeSet::internal);
            internal[c.level].push_back(c);
            for (int i = 0; i < 8; ++i) {
                const TreeCell ch = child(c, i);
                set.set(ch.root, node_code(ch), detail::NodeSet::leaf);
            }
        };
        std::vector<TreeCell> path, cols;
        cols.reserve(64);
        for (int k = max_level_ - 1; k >= 1; --k) {
            // internal[k] does not grow while level k is processed (splits create internal nodes above k only)
            const std::size_t n = internal[k].size();
            for (std::size_t i = 0; i < n; ++i) {
                const TreeCell p = internal[k][i];
                cols.clear();
                for_each_colleague(p, kind, [&](const TreeCell& col) {
                    cols.push_back(col);
                    set.prefetch(col.root, node_code(col));
                });
                for (const TreeCell& col : cols) {
                    if (present(col)) continue;
                    path.clear();
                    TreeCell q = col;
                    do {
                        q = parent(q);
                        path.push_back(q);
                    } while (!present(q));
                    HEXGEN_ASSERT(set.state(q.root, node_code(q)) == detail::NodeSet::leaf,
                                  "nearest present ancestor must be a leaf");
                    // q is an original leaf unless an earlier split of this pass created it
                    const std::ptrdiff_t idx = original_leaf_index(q);
                    if (idx >= 0) split_old[static_cast<std::size_t>(idx)] = 1;
                    for (std::size_t j = path.size(); j-- > 0;) split(path[j]);
                    changed = true;
                }
            }
            options_.progress.report("tree.balance", double(max_level_ - k) / std::max(1, max_level_));
        }
        if (changed) rebuild_from_set(set, split_old);
        options_.progress.report("tree.balance", 1.0);
    }

    /// True if neighbours of the given kind differ by at most one level. Near-linear (hash set of cells).
    bool is_balanced(Connect kind = Connect::Vertex) const {
        detail::NodeSet set(cells_.size() + cells_.size() / 6 + 16, 3 * max_level_ + 1, frames_.size());
        std::vector<std::vector<TreeCell>> internal(depth + 1);
        build_node_set(set, internal);
        std::vector<TreeCell> cols;
        cols.reserve(64);
        for (int k = 1; k < max_level_; ++k)
            for (const TreeCell& p : internal[k]) {
                cols.clear();
                for_each_colleague(p, kind, [&](const TreeCell& col) {
                    cols.push_back(col);
                    set.prefetch(col.root, node_code(col));
                });
                for (const TreeCell& col : cols)
                    if (set.state(col.root, node_code(col)) == detail::NodeSet::empty) return false;
            }
        return true;
    }

    // ---- output --------------------------------------------------------------------------------------------
    /// The leaves as cells only (corner 0 key, level, handle; see leaf_mesh.hpp): what leaf_mesh() gives without
    /// the vertex welding, in the same order. axis_cubes is true when every root frame has the unit axes.
    LeafCells leaf_cells() const {
        LeafCells lc;
        const int M = max_level_;
        lc.max_level = M;
        const std::size_t n = cells_.size();
        lc.corner.resize(n);
        lc.level.resize(n);
        lc.leaf.resize(n);
        for (const Frame& f : frames_)
            for (int a = 0; a < 3; ++a)
                for (int d = 0; d < 3; ++d) lc.axis_cubes = lc.axis_cubes && f.axes[a][d] == (a == d ? 1 : 0);
        const int shift = depth - M;
        parallel_for(n, options_.threads, [&](std::size_t i) {
            const TreeCell& c = cells_[i];
            const Frame& f = frames_[c.root];
            const Local l = anchor(c);
            const Local s{l[0] >> shift, l[1] >> shift, l[2] >> shift};
            GridKey g;
            for (int d = 0; d < 3; ++d) g[d] = (f.corner[d] << M) + f.axes[0][d] * s[0] + f.axes[1][d] * s[1] + f.axes[2][d] * s[2];
            lc.corner[i] = g;
            lc.level[i] = c.level;
            lc.leaf[i] = static_cast<std::int32_t>(i);
        }, 4096);
        return lc;
    }

    /// The leaves as a non-conforming hex mesh with exact keys at the scale of max_level() (see leaf_mesh.hpp).
    /// Vertices are numbered in order of first appearance (leaf order, then VTK corner order). With
    /// TreeOptions::threads > 1 the welding runs on that many threads, each owning the keys of one hash shard;
    /// the shards' first-appearance lists are merged, so the result is the same on any thread count.
    LeafMesh leaf_mesh() const {
        LeafMesh m;
        const int M = max_level_;
        m.max_level = M;
        m.origin = policy_.origin();
        m.unit = policy_.unit() / static_cast<double>(std::int64_t{1} << M);
        const std::size_t n = cells_.size();
        m.hexes.resize(n);
        m.level.resize(n);
        m.leaf.resize(n);
        m.parent.resize(n);
        m.root.resize(n);
        const int shift = depth - M;
        auto corner_key = [&](const TreeCell& c, const Local& l) {
            const Frame& f = frames_[c.root];
            const Local s{l[0] >> shift, l[1] >> shift, l[2] >> shift};
            GridKey g;
            for (int d = 0; d < 3; ++d) g[d] = (f.corner[d] << M) + f.axes[0][d] * s[0] + f.axes[1][d] * s[1] + f.axes[2][d] * s[2];
            return g;
        };
        // welding: shard s owns the keys whose shard hash is s; per shard, keys in first-appearance order and
        // the position (8 * leaf + corner) of that first appearance
        const int shards = n < 20000 ? 1 : std::clamp(resolve_threads(options_.threads), 1, 16);
        auto shard_of = [shards](const GridKey& g) {
            const std::uint64_t h = static_cast<std::uint64_t>(g[0]) * 0x9e3779b97f4a7c15ULL ^
                                    static_cast<std::uint64_t>(g[1]) * 0xc2b2ae3d27d4eb4fULL ^
                                    static_cast<std::uint64_t>(g[2]) * 0x165667b19e3779f9ULL;
            return static_cast<int>((h >> 40) % static_cast<std::uint64_t>(shards));
        };
        std::vector<std::vector<GridKey>> shard_keys(shards);
        std::vector<std::vector<std::uint64_t>> shard_first(shards);
        std::vector<std::uint8_t> owner(shards > 1 ? 8 * n : 0);
        // keys packed into one word (relative to the key box of the roots) when the box allows it
        GridKey klo{INT64_MAX, INT64_MAX, INT64_MAX}, khi{INT64_MIN, INT64_MIN, INT64_MIN};
        for (const Frame& f : frames_)
            for (int q = 0; q < 8; ++q)
                for (int d = 0; d < 3; ++d) {
                    const std::int64_t e = std::int64_t{1} << M;
                    const std::int64_t g = (f.corner[d] << M) + f.axes[0][d] * e * hex_topology::corner_coords[q][0] +
                                           f.axes[1][d] * e * hex_topology::corner_coords[q][1] +
                                           f.axes[2][d] * e * hex_topology::corner_coords[q][2];
                    klo[d] = std::min(klo[d], g);
                    khi[d] = std::max(khi[d], g);
                }
        int kbits = 0;
        for (int d = 0; d < 3 && !frames_.empty(); ++d)
            while (kbits < 63 && ((static_cast<std::uint64_t>(khi[d] - klo[d])) >> kbits) != 0) ++kbits;
        const bool pack = !frames_.empty() && 3 * kbits <= 63;
        parallel_for(static_cast<std::size_t>(shards), shards, [&](std::size_t s) {
            const std::size_t expect = (n + n / 2) / static_cast<std::size_t>(shards) + 64;  // vertices <= ~1.4 leaves
            detail::KeyIndex wide(pack ? 16 : expect);
            detail::U64KeyMap<-1> narrow(pack ? expect : 16);
            auto& keys = shard_keys[s];
            auto& first = shard_first[s];
            keys.reserve((n + n / 4) / static_cast<std::size_t>(shards) + 64);
            first.reserve(keys.capacity());
            for (std::size_t i = 0; i < n; ++i) {
                const TreeCell& c = cells_[i];
                // corner q = corner 0 + the root axes times the cell edge (anchors and edges are multiples of 2^shift)
                const GridKey g0 = corner_key(c, anchor(c));
                const std::int64_t e = edge(c.level) >> shift;
                const Frame& f = frames_[c.root];
                for (int q = 0; q < 8; ++q) {
                    const auto& cc = hex_topology::corner_coords[q];
                    GridKey g;
                    for (int d = 0; d < 3; ++d) g[d] = g0[d] + e * (cc[0] * f.axes[0][d] + cc[1] * f.axes[1][d] + cc[2] * f.axes[2][d]);
                    if (shards > 1) {
                        if (shard_of(g) != static_cast<int>(s)) continue;
                        owner[8 * i + q] = static_cast<std::uint8_t>(s);
                    }
                    bool inserted = false;
                    std::int32_t v;
                    if (pack) {
                        const std::uint64_t pk = ((static_cast<std::uint64_t>(g[2] - klo[2]) << kbits | static_cast<std::uint64_t>(g[1] - klo[1])) << kbits) |
                                                 static_cast<std::uint64_t>(g[0] - klo[0]);
                        v = narrow.insert(pk, static_cast<std::int32_t>(keys.size()));
                        inserted = v == static_cast<std::int32_t>(keys.size());
                    } else {
                        v = wide.find_or_insert(g, static_cast<std::int32_t>(keys.size()), inserted);
                    }
                    if (inserted) {
                        keys.push_back(g);
                        first.push_back(8 * i + q);
                    }
                    m.hexes[i][q] = v;
                }
            }
        }, 1);
        // merge the shards by first appearance: global vertex ids
        std::vector<std::vector<std::int32_t>> global(shards);
        std::size_t total = 0;
        for (int s = 0; s < shards; ++s) {
            global[s].resize(shard_keys[s].size());
            total += shard_keys[s].size();
        }
        m.keys.resize(total);
        {
            std::vector<std::size_t> at(shards, 0);
            for (std::size_t v = 0; v < total; ++v) {
                int best = -1;
                for (int s = 0; s < shards; ++s)
                    if (at[s] < shard_first[s].size() && (best < 0 || shard_first[s][at[s]] < shard_first[best][at[best]])) best = s;
                m.keys[v] = shard_keys[best][at[best]];
                global[best][at[best]++] = static_cast<std::int32_t>(v);
            }
        }
        // per-leaf data (parent ids: root * 2^(3M-2) + level-marked code of the parent (unique), or dense ids if
        // that overflows) and the global corner ids
        int root_bits = 1;
        while ((std::size_t{1} << root_bits) < frames_.size()) ++root_bits;
        const bool packed = (M == 0) || (3 * M - 2 + root_bits <= 62);
        parallel_for(n, options_.threads, [&](std::size_t i) {
            const TreeCell& c = cells_[i];
            if (shards > 1)
                for (int q = 0; q < 8; ++q) m.hexes[i][q] = global[owner[8 * i + q]][m.hexes[i][q]];
            m.level[i] = c.level;
            m.leaf[i] = static_cast<std::int32_t>(i);
            m.root[i] = c.root;
            if (c.level == 0) m.parent[i] = -1;
            else if (packed) m.parent[i] = static_cast<std::int64_t>((static_cast<std::uint64_t>(c.root) << (3 * M - 2)) | node_code(parent(c)));
        }, 4096);
        if (!packed) {
            std::unordered_map<std::int32_t, std::unordered_map<std::uint64_t, std::int64_t>> dense_by_root;
            std::int64_t next_dense = 0;
            for (std::size_t i = 0; i < n; ++i) {
                const TreeCell& c = cells_[i];
                if (c.level == 0) continue;
                auto& mp = dense_by_root[c.root];
                const std::uint64_t code = node_code(parent(c));
                auto it = mp.find(code);
                if (it == mp.end()) it = mp.emplace(code, next_dense++).first;
                m.parent[i] = it->second;
            }
        }
        m.points.resize(m.keys.size());
        parallel_for(m.keys.size(), options_.threads, [&](std::size_t v) {
            m.points[v] = m.origin + m.unit * Point(double(m.keys[v][0]), double(m.keys[v][1]), double(m.keys[v][2]));
        }, 4096);
        return m;
    }

    /// Root cells adjacent to root r (sharing at least one corner), excluding r.
    const std::vector<std::int32_t>& root_adjacent(std::int32_t r) const { return root_adj_[r]; }

private:
    struct Frame {
        IVec3 corner{};
        std::array<IVec3, 3> axes{};
        std::array<std::array<std::int64_t, 3>, 3> adj{};  // adjugate of the axis matrix
        std::int64_t det = 1;
        Eigen::Matrix3d inverse = Eigen::Matrix3d::Identity();
    };

    static Frame make_frame(const RootCell& rc) {
        Frame f;
        f.corner = rc.corner;
        f.axes = rc.axes;
        // M(i,j) = axes[j][i]
        auto M = [&](int i, int j) { return rc.axes[j][i]; };
        f.det = M(0, 0) * (M(1, 1) * M(2, 2) - M(1, 2) * M(2, 1)) - M(0, 1) * (M(1, 0) * M(2, 2) - M(1, 2) * M(2, 0)) +
                M(0, 2) * (M(1, 0) * M(2, 1) - M(1, 1) * M(2, 0));
        if (f.det <= 0) throw Error("root cell axes must be right-handed (positive determinant)");
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) {
                // adj(i,j) = cofactor(j,i)
                const int r0 = (j + 1) % 3, r1 = (j + 2) % 3, c0 = (i + 1) % 3, c1 = (i + 2) % 3;
                f.adj[i][j] = M(r0, c0) * M(r1, c1) - M(r0, c1) * M(r1, c0);
            }
        Eigen::Matrix3d A;
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) A(i, j) = double(M(i, j));
        f.inverse = A.inverse();
        return f;
    }

    void build_root_adjacency() {
        const std::size_t n = frames_.size();
        root_adj_.assign(n, {});
        detail::KeyIndex index(8 * n + 16);
        std::vector<std::vector<std::int32_t>> at_vertex;
        for (std::size_t r = 0; r < n; ++r) {
            const Frame& f = frames_[r];
            for (int q = 0; q < 8; ++q) {
                GridKey g;
                for (int d = 0; d < 3; ++d)
                    g[d] = f.corner[d] + f.axes[0][d] * hex_topology::corner_coords[q][0] +
                           f.axes[1][d] * hex_topology::corner_coords[q][1] + f.axes[2][d] * hex_topology::corner_coords[q][2];
                bool ins = false;
                const std::int32_t v = index.find_or_insert(g, static_cast<std::int32_t>(at_vertex.size()), ins);
                if (ins) at_vertex.emplace_back();
                at_vertex[v].push_back(static_cast<std::int32_t>(r));
            }
        }
        for (const auto& list : at_vertex)
            for (std::int32_t a : list)
                for (std::int32_t b : list)
                    if (a != b) root_adj_[a].push_back(b);
        for (auto& l : root_adj_) {
            std::sort(l.begin(), l.end());
            l.erase(std::unique(l.begin(), l.end()), l.end());
        }
    }

    /// Inserts every leaf and all its ancestors; internal[k] lists the internal cells of level k.
    void build_node_set(detail::NodeSet& set, std::vector<std::vector<TreeCell>>& internal) const {
        for (std::size_t i = 0; i < cells_.size(); ++i) {
            if (i + 16 < cells_.size()) set.prefetch(cells_[i + 16].root, node_code(cells_[i + 16]));
            const TreeCell& c = cells_[i];
            set.set(c.root, node_code(c), detail::NodeSet::leaf);
            TreeCell p = c;
            while (p.level > 0) {
                p = parent(p);
                if (!set.set(p.root, node_code(p), detail::NodeSet::internal)) break;
                internal[p.level].push_back(p);
            }
        }
    }

    /// Emits the leaves below cell c (present in set) in Morton order.
    void emit_leaves(const detail::NodeSet& set, const TreeCell& c, std::vector<TreeCell>& out) const {
        const std::uint8_t st = set.state(c.root, node_code(c));
        HEXGEN_ASSERT(st != detail::NodeSet::empty, "incomplete tree");
        if (st == detail::NodeSet::leaf) {
            out.push_back(c);
            return;
        }
        for (int i = 0; i < 8; ++i) emit_leaves(set, child(c, i), out);
    }

    /// Index of c in the leaf array, -1 if c is not one of its leaves.
    std::ptrdiff_t original_leaf_index(const TreeCell& c) const {
        const auto it = std::lower_bound(cells_.begin(), cells_.end(), c, [](const TreeCell& a, const TreeCell& b) {
            return a.root < b.root || (a.root == b.root && a.morton < b.morton);
        });
        if (it != cells_.end() && it->root == c.root && it->morton == c.morton && it->level == c.level)
            return it - cells_.begin();
        return -1;
    }

    void rebuild_from_set(const detail::NodeSet& set, const std::vector<std::uint8_t>& split_old) {
        std::vector<TreeCell> out;
        out.reserve(set.size());
        for (std::size_t i = 0; i < cells_.size(); ++i) {
            if (split_old[i]) emit_leaves(set, cells_[i], out);
            else out.push_back(cells_[i]);
        }
        cells_.swap(out);
        finish_update();
    }

    /// Splits the marked leaves; if children != null it receives the handles of all new children.
    void split_marked(const std::vector<std::uint8_t>& mark, std::vector<std::int32_t>* children) {
        std::size_t count = 0;
        for (std::uint8_t m : mark) count += m;
        if (children) children->clear();
        if (count == 0) return;
        const std::size_t total = cells_.size() + 7 * count;
        if (total > options_.max_cells)
            throw Error("cell budget of " + std::to_string(options_.max_cells) + " exceeded: splitting " +
                        std::to_string(count) + " leaves would give " + std::to_string(total) +
                        " (raise TreeOptions::max_cells or lower the levels)");
        std::vector<TreeCell> out;
        out.reserve(total);
        if (children) children->reserve(8 * count);
        for (std::size_t i = 0; i < cells_.size(); ++i) {
            if (!mark[i]) {
                out.push_back(cells_[i]);
                continue;
            }
            for (int q = 0; q < 8; ++q) {
                if (children) children->push_back(static_cast<std::int32_t>(out.size()));
                out.push_back(child(cells_[i], q));
            }
        }
        cells_.swap(out);
        finish_update();
    }

    void finish_update() {
        int ml = 0;
        std::size_t r = 0;
        for (std::size_t i = 0; i < cells_.size(); ++i) {
            ml = std::max<int>(ml, cells_[i].level);
            while (r <= static_cast<std::size_t>(cells_[i].root)) root_begin_[r++] = i;
        }
        while (r <= frames_.size()) root_begin_[r++] = cells_.size();
        max_level_ = ml;
    }

    Policy policy_;
    TreeOptions options_;
    std::vector<Frame> frames_;
    std::vector<std::vector<std::int32_t>> root_adj_;
    std::vector<TreeCell> cells_;
    std::vector<std::size_t> root_begin_;
    int max_level_ = 0;
    RefineStats stats_{};
};

/// Public balance predicate (see Tree::is_balanced).
template <class T>
bool is_balanced(const T& tree, Connect kind) {
    return tree.is_balanced(kind);
}

/// The leaves as a non-conforming HexMesh (exactly the LeafMesh geometry) with "level" and "root" cell attributes.
template <class Policy>
HexMesh to_hex_mesh(const Tree<Policy>& tree) {
    LeafMesh lm = tree.leaf_mesh();
    HexMesh h;
    h.points = std::move(lm.points);
    h.hexes = std::move(lm.hexes);
    auto& lev = h.cell_attributes["level"];
    lev.assign(lm.level.begin(), lm.level.end());
    auto& root = h.cell_attributes["root"];
    root.assign(lm.root.begin(), lm.root.end());
    return h;
}

HEXGEN_NAMESPACE_END
