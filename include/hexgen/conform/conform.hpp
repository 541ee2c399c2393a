// hexgen/conform/conform.hpp
// The common interface of the conform stage: a strongly balanced tree in, a conforming all-hex mesh out.
//
//   template <class ConformPolicy, class TreeT>
//   ConformResult conform(TreeT& tree, const ConformOptions& options);
//
// TreeT is any tree with the hand-over members agreed with the tree stage:
//   LeafMesh leaf_mesh() const;  void split_leaves(std::span<const std::int32_t> handles);
//   void balance();  (strong, vertex balance by default)   std::size_t num_leaves() const;
// ConformPolicy is a type with
//   template <class TreeT> static HexMesh run(TreeT& tree, const ConformOptions&, ConformReport&);
// that may refine the tree further (the propagation it needs, counted in the report) and returns the mesh.
// Models: TwoRefinement (two_refinement.hpp: pillowing + 2-refinement templates); a 3-refinement baseline
// fits the same interface.
// Output guarantee of every policy: no hanging node, every interior face shared by exactly two hexes, the
// boundary a closed 2-manifold, every hex positive at all corners, the hexes fill the leaves' volume; the
// mesh carries the cell attribute "level" (the tree level the hex comes from; template hexes carry the
// coarse level of their interface), "transition" (1 for template hexes) and boundary quads.
#pragma once
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "../core/hex_mesh.hpp"
#include "../core/parallel.hpp"
#include "../quality/scaled_jacobian.hpp"
#include "transition_analysis.hpp"

HEXGEN_NAMESPACE_BEGIN

/// Options of the conform stage (all policies; a policy ignores what it does not use).
struct ConformOptions {
    int threads = 1;                 ///< threads for parallel loops (<= 0: all hardware threads)
    int max_iterations = 0;          ///< cap on refine/re-balance rounds before giving up (throws); 0 = no cap
                                     ///< (the default: the rounds only add splits, bounded by full refinement)
    double pillow_distance = 0.5;    ///< pillow copy offset, as a fraction of the coarse edge (note: 1/2)
    bool tuned_template = true;      ///< 2-refinement: tuned template node positions (octree: see octree_table, RD:
                                     ///< the `tuned` column of two_refinement_template.hpp); false: the canonical ones
    bool octree_table = true;        ///< octree 2-refinement, with tuned_template: the `octree` column (worst hex
                                     ///< before smoothing 0.204) instead of `tuned` (0.139)
    int smoothing_sweeps = 0;        ///< local optimisation sweeps of the stage's new nodes around poor hexes
                                     ///< (0 = off; 8 lift the worst case of all 2x2x2 patterns 0.204 -> 0.220)
    double smoothing_threshold = 0.22;  ///< ... hexes below this scaled Jacobian are the poor ones
    bool compute_quality = true;     ///< fill min / mean scaled Jacobian in the report
    bool shifted_blocks = true;      ///< octree 2-refinement: pair refined cells in 2x2x2 blocks on the grid shifted
                                     ///< per level by the offset needing the fewest splits (false: octree siblings)
    bool region_offsets = false;     ///< octree 2-refinement with shifted_blocks: one block offset per region of refined
                                     ///< cells of a level (cells whose parents touch), the cheapest for that region,
                                     ///< regions that come within one cell of each other merged (false: one offset per
                                     ///< level). Off by default: 1000 random trees 18,355 propagated splits against
                                     ///< 17,916 per level (merges re-block), 15,207 against 15,364 with the offset trial
    std::int64_t offset_trial_budget = 1000000;  ///< octree 2-refinement: choose each level's block offset by running
                                     ///< the closure with all 8 (fewest splits) when leaves x (8 x levels + 1) stays
                                     ///< within this; above it (large trees) the closure's estimate is used; 0 = never
    std::int64_t fix_lookahead_budget = 1000000;  ///< octree 2-refinement: an unpillowable transition node takes
                                     ///< the fix (minimal set of coarse octants to split) whose cascade of further
                                     ///< fixes needs the fewest splits, each tried and undone in the closure, while
                                     ///< the tried splits stay within this many per closure run; beyond it, and with
                                     ///< 0, the block-cost estimate alone (detail/refinement_closure.hpp lookahead())
    /// octree 2-refinement: optional domain whose propagation matters (e.g. the cells inside the surface, which the
    /// pipeline keeps): domain(corner, level, max_level) is true when the leaf cell at level `level` with min
    /// corner key `corner` (the tree's leaf_cells() keys, in cells of level max_level) lies in it. When set, the fix
    /// lookahead and the offset trial minimise the splits of cells inside the domain first (a cell is inside
    /// when the leaf of the tree it lies in is), the splits in all as the tie-break, and the lookahead's trial
    /// bound applies to the domain splits. Called from several threads (ConformOptions::threads). Empty (the
    /// default): every split counts the same.
    std::function<bool(const GridKey& corner, int level, int max_level)> domain{};
};

/// What the stage did.
struct ConformReport {
    std::string policy;                      ///< policy name
    std::int64_t requested_splits = 0;       ///< leaves the caller asked to split (refine-once entry point)
    std::int64_t pairing_splits = 0;         ///< leaves split by the sibling (pairing) rule
    std::int64_t non_manifold_splits = 0;    ///< leaves split to make non-manifold / twisted nodes pillowable
    std::int64_t balance_splits = 0;         ///< leaves split by re-balancing
    int iterations = 0;                      ///< refine / re-balance rounds
    std::int64_t leaves = 0;                 ///< leaves of the final tree
    std::int64_t transition_faces = 0;
    std::int64_t transition_nodes = 0;
    std::int64_t non_manifold_nodes = 0;     ///< in the final tree (all pillowable)
    std::int64_t pillow_nodes = 0;           ///< coarse-side copies made by the pillow
    std::int64_t template_hexes = 0;
    std::int64_t hexes_out = 0;
    std::int64_t vertices_out = 0;
    std::vector<InterfaceSummary> interfaces;  ///< final per-level counts
    double time_prepare_s = 0;               ///< pairing + non-manifold fix-ups + re-balancing (tree work)
    double time_analysis_s = 0;              ///< transition analysis of the final tree
    double time_pillow_s = 0;
    double time_templates_s = 0;
    double time_quality_s = 0;
    double time_total_s = 0;
    double min_scaled_jacobian = 0;          ///< of the output: after the optional smoothing_sweeps, before later stages
    double mean_scaled_jacobian = 0;
    std::int64_t inverted_hexes = 0;         ///< scaled Jacobian <= 0 (must be 0)

    std::int64_t propagated_splits() const { return pairing_splits + non_manifold_splits + balance_splits; }
};

struct ConformResult {
    HexMesh mesh;
    ConformReport report;
};

/// Runs a conform policy on a tree (see the header comment for the requirements).
template <class ConformPolicy, class TreeT>
ConformResult conform(TreeT& tree, const ConformOptions& options = {}) {
    ConformResult r;
    r.mesh = ConformPolicy::run(tree, options, r.report);
    return r;
}

namespace detail {
inline double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// Min / mean scaled Jacobian and inverted count of a conform policy's output into its report.
inline void fill_quality(const HexMesh& mesh, const ConformOptions& opt, ConformReport& rep) {
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<double> sj(mesh.hexes.size());
    parallel_for(sj.size(), opt.threads, [&](std::size_t i) { sj[i] = scaled_jacobian(mesh.corners(static_cast<Index>(i))); });
    double mn = 1.0, sum = 0.0;
    std::int64_t bad = 0;
    for (double q : sj) {
        mn = std::min(mn, q);
        sum += q;
        bad += q <= 0.0;
    }
    rep.min_scaled_jacobian = sj.empty() ? 0.0 : mn;
    rep.mean_scaled_jacobian = sj.empty() ? 0.0 : sum / static_cast<double>(sj.size());
    rep.inverted_hexes = bad;
    rep.time_quality_s += seconds_since(t0);
}
}  // namespace detail

HEXGEN_NAMESPACE_END
