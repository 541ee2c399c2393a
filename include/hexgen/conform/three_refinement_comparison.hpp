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
#pragma once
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
    double min_sj = 0, mean_sj = 0;
    bool valid = false;                    ///< validate_mesh(output).ok() and no inverted hex
    double seconds = 0;
};

struct ComparisonSetup {
    std::int64_t initial_hexes = 0, initial_vertices = 0, tree_leaves = 0;
    std::vector<ComparisonRow> rows;
};

/// with_all8_rule adds a fourth row: 3-refinement whose non-template hexes always get all 8 nodes marked.
inline ComparisonSetup refinement_comparison(const SurfaceMesh& surface, double cell_edge, const std::vector<RefineRegion>& regions,
                                             int threads = 1, bool with_all8_rule = false) {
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
        row.min_sj = r.report.min_scaled_jacobian;
        row.mean_sj = r.report.mean_scaled_jacobian;
        ValidateOptions vo;
        vo.threads = threads;
        row.valid = validate_mesh(r.mesh, vo).ok() && r.report.inverted_hexes == 0;
        row.seconds = r.report.time_total_s;
        out.rows.push_back(row);
    };
    {
        Tree<CubeCell> t = base;
        add("2-refinement + pillowing (ours)", conform_two_refinement(t, std::span<const std::int32_t>(request), opt));
    }
    add("3-refinement", conform_three_refinement(base, std::span<const std::int32_t>(request), opt));
    add("3-refinement + pillowing", conform_three_refinement_pillowed(base, std::span<const std::int32_t>(request), opt));
    if (with_all8_rule)
        add("3-refinement, literal all-8 propagation", conform_three_refinement(base, std::span<const std::int32_t>(request), opt, false));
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
