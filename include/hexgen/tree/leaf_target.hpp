// hexgen/tree/leaf_target.hpp
// choose_leaf_targets: the max level (and error-function tolerance) at which a tree refined with the paper's
// error function and 2:1 balanced has about a wanted number of leaves.
//
// Inputs: a cell policy (the roots), a distance field for error_function (e.g. a SurfaceIndex), the wanted
// balanced leaf counts, LeafTargetOptions and the TreeOptions to build with (max_level is ignored).
// Output: per target a LeafTargetChoice {tolerance, level, leaves}: `leaves` is the balanced leaf count the
// search saw at that (tolerance, level), which a fresh refine(error_function(field, {tolerance})) +
// balance() at max_level = level reproduces (refinement is deterministic).
//
// Search: for each tolerance t0, t0*step, t0*step^2, ... (at most `tolerances` values, probed only as needed)
// one tree is refined level by level (max_level 1, 2, ...); after each level a copy is balanced and counted,
// until the count passes overshoot x the largest target, stops growing for two levels (the error function is
// met everywhere: a smaller tolerance is needed for more leaves), or the level reaches max_level. A target
// takes the largest tolerance whose sequence reaches half of it, and the level whose count is nearest to it in
// log scale. Cost: about that of refining and balancing the largest tree once per probed tolerance.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <span>
#include <vector>

#include "../core/config.hpp"
#include "../core/error.hpp"
#include "criteria.hpp"
#include "tree.hpp"

HEXGEN_NAMESPACE_BEGIN

struct LeafTargetOptions {
    double tolerance = 0.02;   ///< first error-function tolerance (ErrorFunctionOptions::tolerance); default 0.02
    double step = 0.25;        ///< factor between successive tolerances; default 0.25
    int tolerances = 5;        ///< most tolerances probed; default 5
    int max_level = 14;        ///< deepest level probed; default 14
    double overshoot = 1.5;    ///< a sequence stops once its count passes overshoot x the largest target; default 1.5
};

struct LeafTargetChoice {
    double target = 0;       ///< the wanted balanced leaf count
    double tolerance = 0;    ///< error-function tolerance to use
    int level = 0;           ///< TreeOptions::max_level to use
    std::size_t leaves = 0;  ///< balanced leaves seen at (tolerance, level)
};

/// Balanced leaf counts of error-function refinement at max levels 1, 2, ... (index level - 1), see the file
/// comment for when the sequence stops.
template <class Policy, class Field>
std::vector<std::size_t> balanced_leaves_by_level(const Policy& policy, const Field& field, double tolerance,
                                                  double stop_above, int max_level, TreeOptions tree_options = {}) {
    tree_options.max_level = 1;
    Tree<Policy> tree(policy, tree_options);
    const auto ef = error_function(field, {.tolerance = tolerance});
    std::vector<std::size_t> out;
    int flat = 0;
    for (int level = 1; level <= std::min(max_level, Tree<Policy>::depth); ++level) {
        tree.set_max_level(level);
        tree.refine(ef);
        Tree<Policy> copy = tree;
        copy.balance();
        const std::size_t n = copy.num_leaves();
        flat = !out.empty() && n == out.back() ? flat + 1 : 0;
        out.push_back(n);
        if (static_cast<double>(n) >= stop_above || flat >= 2) break;
    }
    return out;
}

/// Per target, the (tolerance, level) whose balanced leaf count is nearest it (file comment).
template <class Policy, class Field>
std::vector<LeafTargetChoice> choose_leaf_targets(const Policy& policy, const Field& field,
                                                  std::span<const double> targets, LeafTargetOptions options = {},
                                                  TreeOptions tree_options = {}) {
    if (options.tolerances < 1 || !(options.tolerance > 0) || !(options.step > 0 && options.step < 1))
        throw Error("choose_leaf_targets: need tolerances >= 1, tolerance > 0 and 0 < step < 1");
    double largest = 0;
    for (const double t : targets) {
        if (!(t >= 1)) throw Error("choose_leaf_targets: targets must be >= 1 leaf");
        largest = std::max(largest, t);
    }
    struct Probe {
        double tolerance;
        std::vector<std::size_t> leaves;
    };
    std::vector<Probe> probes;
    std::vector<LeafTargetChoice> out;
    for (const double t : targets) {
        std::size_t which = 0;
        for (;; ++which) {
            if (which == probes.size()) {
                if (static_cast<int>(probes.size()) >= options.tolerances) {
                    which = probes.size() - 1;
                    break;
                }
                const double tol = options.tolerance * std::pow(options.step, static_cast<double>(probes.size()));
                probes.push_back({tol, balanced_leaves_by_level(policy, field, tol, options.overshoot * largest,
                                                                options.max_level, tree_options)});
            }
            if (!probes[which].leaves.empty() && static_cast<double>(probes[which].leaves.back()) >= 0.5 * t) break;
        }
        const Probe& p = probes[which];
        LeafTargetChoice c;
        c.target = t;
        c.tolerance = p.tolerance;
        double best = std::numeric_limits<double>::infinity();
        for (std::size_t k = 0; k < p.leaves.size(); ++k) {
            const double e = std::abs(std::log(static_cast<double>(p.leaves[k]) / t));
            if (e < best) {
                best = e;
                c.level = static_cast<int>(k) + 1;
                c.leaves = p.leaves[k];
            }
        }
        out.push_back(c);
    }
    return out;
}

HEXGEN_NAMESPACE_END
