// hexgen/pipeline/stages/conform_stage.hpp
// ConformStage<Policy>: hanging-node removal with a conform policy; UniformRefinement, the exact
// non-adaptive fallback policy.
#pragma once
#include <algorithm>

#include "../../conform/conform.hpp"
#include "../pipeline_state.hpp"

HEXGEN_NAMESPACE_BEGIN

/// Conform policy that makes any balanced tree conforming by refining every leaf to the finest level
/// (a uniform grid is conforming). Exact but not adaptive: a fallback, and a reference in tests.
struct UniformRefinement {
    template <class TreeT>
    static HexMesh run(TreeT& tree, const ConformOptions&, ConformReport& report) {
        int finest = 0;
        for (const auto& c : tree.leaves()) finest = std::max<int>(finest, c.level);
        tree.refine_uniform(finest);
        report.policy = "uniform";
        report.leaves = static_cast<std::int64_t>(tree.num_leaves());
        HexMesh m = to_hex_mesh(tree);
        compute_boundary(m);
        report.hexes_out = m.num_hexes();
        report.vertices_out = m.num_points();
        return m;
    }
};

/// Hanging-node removal with a conform policy (TwoRefinement, ThreeRefinement, UniformRefinement).
template <class ConformPolicy>
struct ConformStage {
    static const char* name() { return "conform"; }
    static MeshStage completes() { return MeshStage::conform; }
    static bool is_prefix() { return false; }
    /// The closure's lookahead minimises the splits of the leaves inside the surface first (ConformOptions::domain:
    /// leaves whose centre has winding number >= 1/2; octree only). Default off: measured on bunny, fandisk, joint,
    /// part, spot, hook (branch conform7, 2026-12-22) the conform output is the same tree and mesh (bunny: 10
    /// lookahead fixes with a choice, each picks the same with the domain first), so the pipeline's hexes and min SJ
    /// are unchanged, while the winding numbers of the leaves cost time (hook conform 4.1 -> 7.5 s, joint 1.4 -> 2.2 s).
    bool inside_domain = false;
    template <class State>
    void run(State& s, StageReport& st) const {
        ConformOptions co;
        co.threads = s.options.threads;
        // the note's tuned template table, not the octree max-min one: after the pipeline's smoothing the
        // octree table measured no better (sweep of sphere, bunny, decimated-max, fandisk, spot, anchor_dense:
        // min SJ 0.493 vs 0.515 on the sphere, 0.124 vs 0.111 on anchor_dense, mean -0.002), although it
        // lifts the conform output's worst hex 0.139 -> 0.204
        co.octree_table = false;
        // one block offset per level as the closure estimates it, not the offsets by trial: the trial runs only
        // on trees small enough for its budget, so a model's mesh would depend on its size class, and it
        // measured worse after the smoothing where it ran (sphere min SJ 0.517 -> 0.481, ellipsoid 0.564 ->
        // 0.480, both with more hexes); fig6_comparison and the conform tests keep it on
        co.offset_trial_budget = 0;
        if (inside_domain && s.index) {
            // the domain: leaves whose centre is inside the surface (the cells the pipeline keeps)
            const Point o = s.tree->policy().origin();
            const double u = s.tree->policy().unit();
            co.domain = [idx = s.index, o, u](const GridKey& corner, int level, int max_level) {
                const double k = u / static_cast<double>(std::int64_t{1} << max_level);
                const double h = 0.5 * static_cast<double>(std::int64_t{1} << (max_level - level));
                const Point c = o + k * Point(static_cast<double>(corner[0]) + h, static_cast<double>(corner[1]) + h, static_cast<double>(corner[2]) + h);
                return idx->inside(c);
            };
        }
        ConformResult r = conform<ConformPolicy>(*s.tree, co);
        s.mesh = std::move(r.mesh);
        if (s.mesh.boundary.empty()) compute_boundary(s.mesh);
        st.cells = s.tree->num_leaves();
        s.tree.reset();  // the tree is not needed any more: free its memory
    }
};

HEXGEN_NAMESPACE_END
