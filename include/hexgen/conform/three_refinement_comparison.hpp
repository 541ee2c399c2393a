// hexgen/conform/three_refinement_comparison.hpp
// The paper's Fig. 6 comparison as a reusable routine: a uniform octree (Tree<CubeCell>, every leaf at one
// level) around a closed surface, a set of regions (spheres and boxes) refined once, conformed by
// 2-refinement with pillowing (TwoRefinement), node-marking 3-refinement, and 3-refinement with pillowing.
//
// Input: the surface, the cell edge of the uniform grid, the regions. The "initial mesh" is the set of
// leaves whose centre is inside the surface (winding number >= 1/2) -- the head mesh of Fig. 6; the
// request is the inside leaves whose centre lies in a region. Every scheme runs on the whole uniform tree
// (the 2-refinement needs the tree), and its counts are reported for the head as
//   head hexes = inside leaves + (hexes out - leaves of the tree), likewise for vertices,
// i.e. the initial head mesh plus everything the scheme added. min / mean scaled Jacobian are of the whole
// output, before smoothing. Output: one ComparisonRow per scheme.
// Head-only counts (ComparisonRow::head_*, the paper's way of counting Fig. 6): the 3-refinements run on the
// head mesh alone (the inside leaves as a conforming hex mesh: propagation stops at the head's surface); the
// 2-refinement needs the whole box tree, so its output is restricted to the head: the hexes whose centroid
// lies in an inside leaf of the initial uniform tree (every output hex lies inside one initial leaf: fine
// leaves inside their ancestor, pillow and template hexes inside their coarse leaf), their vertices, and the
// propagated splits of initial-inside cells' descendants (splits of cells whose centre is in an inside leaf).
#pragma once
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "../geometry/surface_index.hpp"
#include "../tree/cube_cell.hpp"
#include "../tree/tree.hpp"
#include "three_refinement.hpp"
#include "two_refinement.hpp"
#include "validate.hpp"

HEXGEN_NAMESPACE_BEGIN

struct RefineRegion {
    Point center = Point::Zero();  ///< sphere centre, or box centre
    Vec3 half = Vec3::Zero();      ///< box half sizes (used when radius <= 0)
    double radius = 0;             ///< sphere radius (> 0: a sphere)
    std::string name;
    bool contains(const Point& p) const {
        if (radius > 0) return (p - center).norm() <= radius;
        return ((p - center).cwiseAbs().array() <= half.array()).all();
    }
};

struct ComparisonRow {
    std::string scheme;
    std::int64_t vertices = 0, hexes = 0;  ///< head counts (see the header comment)
    double ratio = 0;                      ///< hexes / initial head hexes
    std::int64_t requested = 0, propagated = 0;
    std::int64_t propagated_pairing = 0, propagated_non_manifold = 0, propagated_balance = 0;  ///< propagated by reason
    double min_sj = 0, mean_sj = 0;
    bool valid = false;                    ///< validate_mesh(output).ok() and no inverted hex
    double seconds = 0;
    std::int64_t head_vertices = 0, head_hexes = 0;  ///< head-only counts (see the header comment)
    double head_ratio = 0;                           ///< head_hexes / initial head hexes
    std::int64_t head_propagated = 0;                ///< propagation inside the head (head-only run / restriction)
    bool head_valid = false;  ///< head-only run: conforming, no inverted or degenerate hex, boundary a closed
                              ///< manifold unless the head mesh's own is not (2-refinement: = valid)
};

/// Where the propagation of the 2-refinement comes from (same tree, request and block offsets as its row): the
/// closure run without rule (3) (block rule + balance only: no transition node is made pillowable) against the
/// full closure, on the box and inside the head, and the transition nodes the block rule alone leaves
/// unpillowable on the coarse side, with how many of them the refined side could pillow without a split
/// (every refined component a straight disk; shared/notes/two-refinement.md §4 table).
struct PropagationBreakdown {
    std::int64_t box_block_only = 0, head_block_only = 0;  ///< splits of the closure without rule (3)
    std::int64_t box_full = 0, head_full = 0;              ///< splits of the full closure (= the row's propagation)
    std::int64_t unpillowable_nodes = 0;                   ///< after the block rule alone, coarse side
    std::int64_t refined_side_pillowable = 0;              ///< of those, pillowable on the refined side
    std::int64_t unpillowable_in_head = 0;                 ///< of those, nodes inside or on an inside leaf
    std::array<std::int64_t, 9> unpillowable_by_refined_octants{};  ///< by the number of refined octants
};

struct ComparisonSetup {
    std::int64_t initial_hexes = 0, initial_vertices = 0, tree_leaves = 0;
    PropagationBreakdown breakdown;  ///< of the 2-refinement row
    bool head_boundary_manifold = false;  ///< the head mesh (inside leaves) has a closed manifold boundary
    std::vector<ComparisonRow> rows;
};

/// with_all8_rule adds a fourth row: 3-refinement whose non-template hexes always get all 8 nodes marked.
/// head_domain: the 2-refinement's closure minimises the splits inside the head first (ConformOptions::domain =
/// the cells in an inside leaf of the uniform tree); false: every split counts the same.
inline ComparisonSetup refinement_comparison(const SurfaceMesh& surface, double cell_edge, const std::vector<RefineRegion>& regions,
                                             int threads = 1, bool with_all8_rule = false, bool head_domain = false) {
    const SurfaceIndex index(surface);
    const Box box = index.surface().points.empty() ? Box{} : [&] { Box b; for (const Point& p : index.surface().points) b.extend(p); return b; }();
    CubeCellOptions co;
    co.root_edge = cell_edge * 4;
    co.max_roots = 1 << 20;
    TreeOptions to;
    to.max_level = 4;
    to.threads = threads;
    Tree<CubeCell> base(CubeCell(box, co), to);
    base.refine_uniform(2);
    const LeafMesh lm = base.leaf_mesh();
    ComparisonSetup out;
    out.tree_leaves = lm.num_leaves();
    std::vector<std::uint8_t> used(lm.num_vertices(), 0);
    std::vector<std::int32_t> request;
    for (Index c = 0; c < lm.num_leaves(); ++c) {
        Point ctr = Point::Zero();
        for (Index v : lm.hexes[c]) ctr += lm.points[v];
        ctr /= 8.0;
        if (!index.inside(ctr)) continue;
        ++out.initial_hexes;
        for (Index v : lm.hexes[c]) used[v] = 1;
        for (const auto& r : regions)
            if (r.contains(ctr)) {
                request.push_back(lm.leaf[c]);
                break;
            }
    }
    for (auto u : used) out.initial_vertices += u;
    const std::int64_t box_v = lm.num_vertices(), box_h = lm.num_leaves();
    ConformOptions opt;
    opt.threads = threads;
    auto add = [&](const std::string& name, const ConformResult& r) {
        ComparisonRow row;
        row.scheme = name;
        row.hexes = out.initial_hexes + (r.report.hexes_out - box_h);
        row.vertices = out.initial_vertices + (r.report.vertices_out - box_v);
        row.ratio = static_cast<double>(row.hexes) / static_cast<double>(out.initial_hexes);
        row.requested = static_cast<std::int64_t>(request.size());
        row.propagated = r.report.propagated_splits();
        row.propagated_pairing = r.report.pairing_splits;
        row.propagated_non_manifold = r.report.non_manifold_splits;
        row.propagated_balance = r.report.balance_splits;
        row.min_sj = r.report.min_scaled_jacobian;
        row.mean_sj = r.report.mean_scaled_jacobian;
        ValidateOptions vo;
        vo.threads = threads;
        row.valid = validate_mesh(r.mesh, vo).ok() && r.report.inverted_hexes == 0;
        row.seconds = r.report.time_total_s;
        out.rows.push_back(row);
    };
    // the head mesh alone: inside leaves as a conforming hex mesh (vertices renumbered), and the request in it
    const double e = cell_edge;
    const Point o = lm.points.empty() ? Point::Zero() : lm.points[lm.hexes[0][0]];
    auto cell_of = [&](const Point& p) {
        GridKey k;
        for (int a = 0; a < 3; ++a) k[a] = static_cast<std::int64_t>(std::floor((p[a] - o[a]) / e));
        return k;
    };
    std::vector<GridKey> inside_cells;
    HexMesh head;
    std::vector<Index> head_request;
    {
        std::vector<Index> id(lm.num_vertices(), invalid_index);
        std::vector<std::uint8_t> req(lm.num_leaves(), 0);
        std::vector<Index> of_handle(lm.num_leaves(), invalid_index);
        for (Index c = 0; c < lm.num_leaves(); ++c) of_handle[lm.leaf[c]] = c;
        for (std::int32_t h : request) req[of_handle[h]] = 1;
        for (Index c = 0; c < lm.num_leaves(); ++c) {
            Point ctr = Point::Zero();
            for (Index v : lm.hexes[c]) ctr += lm.points[v];
            ctr /= 8.0;
            if (!index.inside(ctr)) continue;
            inside_cells.push_back(cell_of(ctr));
            Hex hx;
            for (int j = 0; j < 8; ++j) {
                Index& v = id[lm.hexes[c][j]];
                if (v == invalid_index) {
                    v = head.num_points();
                    head.points.push_back(lm.points[lm.hexes[c][j]]);
                }
                hx[j] = v;
            }
            if (req[c]) head_request.push_back(head.num_hexes());
            head.hexes.push_back(hx);
        }
    }
    std::sort(inside_cells.begin(), inside_cells.end());
    {
        ValidateOptions vo;
        vo.threads = threads;
        out.head_boundary_manifold = validate_mesh(head, vo).boundary_closed_manifold();
    }
    auto in_head = [&](const Point& p) { return std::binary_search(inside_cells.begin(), inside_cells.end(), cell_of(p)); };
    // the 2-refinement's options: with head_domain, the domain is the cells inside an inside leaf of the uniform
    // tree (its level-2 ancestor's corner key, on lm's key grid, is an inside leaf's)
    ConformOptions opt2 = opt;
    if (head_domain) {
        std::vector<GridKey> inside_keys;
        for (Index c = 0; c < lm.num_leaves(); ++c) {
            Point ctr = Point::Zero();
            for (Index v : lm.hexes[c]) ctr += lm.points[v];
            if (index.inside(ctr / 8.0)) inside_keys.push_back(lm.keys[lm.hexes[c][0]]);
        }
        std::sort(inside_keys.begin(), inside_keys.end());
        const int lm_level = lm.max_level;
        opt2.domain = [inside_keys = std::move(inside_keys), lm_level](const GridKey& corner, int, int max_level) {
            const std::int64_t h = std::int64_t{1} << (max_level - 2), u = std::int64_t{1} << (lm_level - 2);
            GridKey k;
            for (int a = 0; a < 3; ++a) k[a] = (corner[a] >= 0 ? corner[a] / h : -((-corner[a] + h - 1) / h)) * u;
            return std::binary_search(inside_keys.begin(), inside_keys.end(), k);
        };
    }
    auto head_only = [&](ComparisonRow& row, const ConformResult& r, bool restrict) {
        if (restrict) {
            std::vector<std::uint8_t> used(r.mesh.points.size(), 0);
            for (Index h = 0; h < r.mesh.num_hexes(); ++h) {
                Point ctr = Point::Zero();
                for (Index v : r.mesh.hexes[h]) ctr += r.mesh.points[v];
                if (!in_head(ctr / 8.0)) continue;
                ++row.head_hexes;
                for (Index v : r.mesh.hexes[h]) used[v] = 1;
            }
            for (auto u : used) row.head_vertices += u;
            row.head_valid = row.valid;
        } else {
            row.head_hexes = r.report.hexes_out;
            row.head_vertices = r.report.vertices_out;
            row.head_propagated = r.report.propagated_splits();
            ValidateOptions vo;
            vo.threads = threads;
            const MeshValidity v = validate_mesh(r.mesh, vo);
            row.head_valid = v.num_hexes > 0 && v.conforming() && v.inverted_hexes == 0 && v.degenerate_hexes == 0 &&
                             r.report.inverted_hexes == 0 && (v.boundary_closed_manifold() || !out.head_boundary_manifold);
        }
        row.head_ratio = static_cast<double>(row.head_hexes) / static_cast<double>(std::max<std::int64_t>(1, out.initial_hexes));
    };
    {
        Tree<CubeCell> t = base;
        const ConformResult r2 = conform_two_refinement(t, std::span<const std::int32_t>(request), opt2);
        add("2-refinement + pillowing (ours)", r2);
        head_only(out.rows.back(), r2, true);
        // propagation inside the head: the split cells of the final tree below the initial level (2) whose
        // centre lies in the head, less the requested cells themselves
        const LeafMesh fin = t.leaf_mesh();
        const int M = fin.max_level;
        GridKey lo{INT64_MAX, INT64_MAX, INT64_MAX};
        for (const GridKey& k : fin.keys)
            for (int d = 0; d < 3; ++d) lo[d] = std::min(lo[d], k[d]);
        std::vector<std::uint8_t> is_request(lm.num_leaves(), 0);
        {
            std::vector<Index> of_handle(lm.num_leaves(), invalid_index);
            for (Index c = 0; c < lm.num_leaves(); ++c) of_handle[lm.leaf[c]] = c;
            for (std::int32_t h : request) is_request[of_handle[h]] = 1;
        }
        std::vector<GridKey> req_keys;
        for (Index c = 0; c < lm.num_leaves(); ++c)
            if (is_request[c]) {
                Point ctr = Point::Zero();
                for (Index v : lm.hexes[c]) ctr += lm.points[v];
                req_keys.push_back(cell_of(ctr / 8.0));
            }
        std::sort(req_keys.begin(), req_keys.end());
        std::vector<std::array<std::int64_t, 4>> split_cells;
        for (Index c = 0; c < fin.num_leaves(); ++c) {
            const GridKey& k = fin.keys[fin.hexes[c][0]];
            for (int l = 2; l < fin.level[c]; ++l) {
                const std::int64_t h = std::int64_t{1} << (M - l);
                std::array<std::int64_t, 4> a{0, 0, 0, l};
                Point ctr;
                for (int d = 0; d < 3; ++d) {
                    a[d] = lo[d] + (k[d] - lo[d]) / h * h;
                    ctr[d] = fin.origin[d] + fin.unit * (static_cast<double>(a[d]) + 0.5 * static_cast<double>(h));
                }
                if (!in_head(ctr)) continue;
                if (l == 2 && std::binary_search(req_keys.begin(), req_keys.end(), cell_of(ctr))) continue;
                split_cells.push_back(a);
            }
        }
        std::sort(split_cells.begin(), split_cells.end());
        split_cells.erase(std::unique(split_cells.begin(), split_cells.end()), split_cells.end());
        out.rows.back().head_propagated = static_cast<std::int64_t>(split_cells.size());
    }
    {
        // the breakdown: the closure of the 2-refinement row again, without and with rule (3)
        Tree<CubeCell> t = base;
        t.split_leaves(std::span<const std::int32_t>(request));
        t.balance();
        const LeafCells cells = detail::tree_leaf_cells(t);
        const detail::BlockOffsets forced = detail::offsets_by_trial(cells, opt2);
        std::vector<std::uint8_t> is_request(lm.num_leaves(), 0), inside_leaf(lm.num_leaves(), 0);
        {
            std::vector<Index> of_handle(lm.num_leaves(), invalid_index);
            for (Index c = 0; c < lm.num_leaves(); ++c) of_handle[lm.leaf[c]] = c;
            for (std::int32_t h : request) is_request[of_handle[h]] = 1;
        }
        for (Index c = 0; c < lm.num_leaves(); ++c) {
            Point ctr = Point::Zero();
            for (Index v : lm.hexes[c]) ctr += lm.points[v];
            inside_leaf[c] = in_head(ctr / 8.0) ? 1 : 0;
        }
        const int L = 2;
        PropagationBreakdown& b = out.breakdown;
        for (const bool fix : {false, true}) {
            detail::BlockOffsets off = forced;
            detail::RefinementClosure C(cells, off, threads, opt.shifted_blocks, opt.region_offsets);
            C.fix_nodes = fix;
            C.lookahead_budget = opt.fix_lookahead_budget;
            C.domain = detail::domain_flags(cells, opt2);
            C.run();
            std::int64_t head = 0;
            std::vector<GridKey> corners;
            // lm's keys are on its own finest level, the cells' keys on the tree's
            const std::int64_t scale = std::int64_t{1} << (cells.max_level - lm.max_level);
            auto key = [&](Index v) { return GridKey{lm.keys[v][0] * scale, lm.keys[v][1] * scale, lm.keys[v][2] * scale}; };
            for (Index c = 0; c < lm.num_leaves(); ++c) {
                const GridKey m = key(lm.hexes[c][0]);
                if (!C.is_internal(m, L)) continue;
                if (!is_request[c] && inside_leaf[c]) ++head;
                if (!fix)
                    for (Index v : lm.hexes[c]) corners.push_back(key(v));
            }
            (fix ? b.box_full : b.box_block_only) = C.total_splits();
            (fix ? b.head_full : b.head_block_only) = head;
            if (fix) continue;
            std::sort(corners.begin(), corners.end());
            corners.erase(std::unique(corners.begin(), corners.end()), corners.end());
            const Point o0 = lm.points[lm.hexes[0][0]];
            const GridKey k0 = key(lm.hexes[0][0]);
            for (const GridKey& K : corners) {
                const int p = C.transition_pattern(K, L);
                if (p < 0 || node_pattern(static_cast<std::uint8_t>(p)).pillowable) continue;
                ++b.unpillowable_nodes;
                ++b.unpillowable_by_refined_octants[std::popcount(static_cast<unsigned>(p))];
                if (node_pattern(static_cast<std::uint8_t>(255u & ~static_cast<unsigned>(p))).pillowable) ++b.refined_side_pillowable;
                // in the head: one of the 8 leaves around the node is an inside leaf (by its centre)
                bool near_head = false;
                for (int q = 0; q < 8 && !near_head; ++q) {
                    Point ctr;
                    for (int a = 0; a < 3; ++a)
                        ctr[a] = o0[a] + lm.unit / static_cast<double>(scale) * static_cast<double>(K[a] - k0[a]) + (((q >> a) & 1) ? 0.5 : -0.5) * e;
                    near_head = in_head(ctr);
                }
                b.unpillowable_in_head += near_head;
            }
        }
    }
    add("3-refinement", conform_three_refinement(base, std::span<const std::int32_t>(request), opt));
    head_only(out.rows.back(), three_refinement(head, head_request, opt), false);
    add("3-refinement + pillowing", conform_three_refinement_pillowed(base, std::span<const std::int32_t>(request), opt));
    head_only(out.rows.back(), three_refinement_pillowed(head, head_request, opt), false);
    if (with_all8_rule) {
        add("3-refinement, literal all-8 propagation", conform_three_refinement(base, std::span<const std::int32_t>(request), opt, false));
        head_only(out.rows.back(), three_refinement(head, head_request, opt, false), false);
    }
    return out;
}

/// The Fig. 6 regions for decimated-max.obj (the Max Planck bust: y up, face towards -z, nose tip at
/// (26, -14, -40), eye sockets around x = -3 and x = 57 at y = 20): two eye spheres and a nose box.
inline std::vector<RefineRegion> max_planck_face_regions() {
    std::vector<RefineRegion> r(3);
    r[0].name = "right eye";
    r[0].center = Point(-3, 22, 8);
    r[0].radius = 20;
    r[1].name = "left eye";
    r[1].center = Point(57, 22, 8);
    r[1].radius = 20;
    r[2].name = "nose";
    r[2].center = Point(26, 2, -20);
    r[2].half = Vec3(16, 32, 20);
    return r;
}

HEXGEN_NAMESPACE_END
