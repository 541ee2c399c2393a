// hexgen/conform/pairing.hpp
// Coupling / pairing rules that make a strongly balanced octree 2-refinable with the block template.
//
// Input: a LeafMesh, its LeafIndex and (for the node rule) its TransitionAnalysis.
// Output: lists of leaves (LeafMesh cell indices) that must be split before the templates apply:
//   sibling_rule_splits        whenever a leaf's sibling was split, the leaf must be split too, so the
//                              refined region of every interface is a union of level-(i-1) cells and its
//                              transition faces come in 2x2 groups (HybridOctree_Hex "RefineBrothers";
//                              shared/notes/two-refinement.md §4). Roots are grouped 2x2x2 on the root grid
//                              ("virtual parents"); at an odd end of the grid a group is smaller.
//   unpillowable_node_splits   for every transition node whose pattern the coarse-side pillow cannot take
//                              (non-manifold pinch or twisted screw, node_patterns.hpp), the smallest set of
//                              coarse octants whose refinement makes it pillowable, each with its 7 siblings.
// Both lists are sorted and free of duplicates. The caller splits them, re-balances and iterates to a fixed
// point. (TwoRefinement on an octree now uses the one-pass closure of detail/refinement_closure.hpp, which
// generalises the sibling rule to blocks on a shifted grid per level; these round-by-round rules are kept as
// the reference and for callers that drive the rounds themselves.)
#pragma once
#include <algorithm>
#include <bit>
#include <vector>

#include "transition_analysis.hpp"

HEXGEN_NAMESPACE_BEGIN

namespace detail {

struct Int64Key {
    std::int64_t v = 0;
    bool operator==(const Int64Key& o) const { return v == o.v; }
};

/// Sibling groups of the leaves: group[c], and per group the number of leaves a complete group has.
struct SiblingGroups {
    std::vector<Index> group_of_leaf;
    std::vector<Index> expected;  ///< 8, or fewer for root groups at an odd end of the root grid
    std::vector<Index> count;     ///< leaves present in the group
    std::vector<Index> offset, members;  ///< CSR lists of the leaves of each group

    SiblingGroups(const LeafMesh& lm, const LeafIndex& ix) : SiblingGroups(lm, KeyBox{ix.lo, ix.hi}) {}
    explicit SiblingGroups(const LeafMesh& lm) : SiblingGroups(lm, KeyBox::of(lm)) {}

    struct KeyBox {
        GridKey lo, hi;
        static KeyBox of(const LeafMesh& lm) {
            KeyBox b{{INT64_MAX, INT64_MAX, INT64_MAX}, {INT64_MIN, INT64_MIN, INT64_MIN}};
            for (const GridKey& k : lm.keys)
                for (int a = 0; a < 3; ++a) {
                    b.lo[a] = std::min(b.lo[a], k[a]);
                    b.hi[a] = std::max(b.hi[a], k[a]);
                }
            return b;
        }
    };
    SiblingGroups(const LeafMesh& lm, const KeyBox& ix) {
        const Index nc = lm.num_leaves();
        const std::int64_t R = std::int64_t{1} << lm.max_level;
        std::array<std::int64_t, 3> dims{};
        for (int a = 0; a < 3; ++a) {
            if ((ix.hi[a] - ix.lo[a]) % R != 0) throw Error("conform: the roots do not tile a box of the key grid");
            dims[a] = (ix.hi[a] - ix.lo[a]) / R;
        }
        FlatKeyMap<Int64Key> id(static_cast<std::size_t>(nc) / 4 + 16);
        group_of_leaf.resize(nc);
        for (Index c = 0; c < nc; ++c) {
            std::int64_t key;
            Index exp = 8;
            if (lm.level[c] > 0) {
                key = lm.parent[c];
            } else {
                const GridKey& m = lm.keys[lm.hexes[c][0]];
                std::array<std::int64_t, 3> g{};
                exp = 1;
                for (int a = 0; a < 3; ++a) {
                    g[a] = (m[a] - ix.lo[a]) / R / 2;
                    exp *= static_cast<Index>(std::min<std::int64_t>(2, dims[a] - 2 * g[a]));
                }
                key = -1 - (g[0] + (dims[0] / 2 + 1) * (g[1] + (dims[1] / 2 + 1) * g[2]));
            }
            const Index fresh = static_cast<Index>(expected.size());
            const Index gi = id.insert(Int64Key{key}, fresh);
            if (gi == fresh) {
                expected.push_back(exp);
                count.push_back(0);
            }
            group_of_leaf[c] = gi;
            ++count[gi];
        }
        offset.assign(expected.size() + 1, 0);
        for (Index c = 0; c < nc; ++c) ++offset[group_of_leaf[c] + 1];
        for (std::size_t g = 0; g < expected.size(); ++g) offset[g + 1] += offset[g];
        members.resize(nc);
        std::vector<Index> fill(offset.begin(), offset.end() - 1);
        for (Index c = 0; c < nc; ++c) members[fill[group_of_leaf[c]]++] = c;
    }
};

}  // namespace detail

/// Leaves whose sibling group is incomplete (some sibling already split).
inline std::vector<Index> sibling_rule_splits(const LeafMesh& lm, const detail::SiblingGroups& groups) {
    std::vector<Index> out;
    for (Index c = 0; c < lm.num_leaves(); ++c) {
        const Index g = groups.group_of_leaf[c];
        if (groups.count[g] < groups.expected[g]) out.push_back(c);
    }
    return out;
}

/// Leaves to split (with their siblings) so that every transition node becomes pillowable.
inline std::vector<Index> unpillowable_node_splits(const LeafMesh& lm, const detail::LeafIndex& ix,
                                                   const detail::SiblingGroups& groups, const TransitionAnalysis& A) {
    std::vector<Index> out;
    for (const TransitionNode& n : A.nodes) {
        if (n.info().pillowable) continue;
        const GridKey& K = lm.keys[n.vertex];
        const std::int64_t h = ix.cell_size(n.level);
        // mirror source of every octant
        std::array<int, 8> src{};
        for (int o = 0; o < 8; ++o) {
            src[o] = o;
            if (!((n.mirrored >> o) & 1)) continue;
            for (int a = 0; a < 3; ++a) {
                const std::int64_t m = K[a] + (((o >> a) & 1) ? 0 : -h);
                if (m < ix.lo[a] || m + h > ix.hi[a]) src[o] ^= 1 << a;
            }
        }
        std::vector<int> cand;
        for (int o = 0; o < 8; ++o)
            if (n.coarse_leaf[o] != invalid_index) cand.push_back(o);
        const unsigned ncand = static_cast<unsigned>(cand.size());
        unsigned best = 0;
        int best_pop = 99;
        for (unsigned s = 1; s < (1u << ncand); ++s) {
            const int pop = std::popcount(s);
            if (pop >= best_pop) continue;
            unsigned inside_fine = 0;
            for (int o = 0; o < 8; ++o)
                if (!((n.mirrored >> o) & 1) && ((n.pattern >> o) & 1)) inside_fine |= 1u << o;
            for (unsigned b = 0; b < ncand; ++b)
                if ((s >> b) & 1) inside_fine |= 1u << cand[b];
            unsigned p = 0;
            for (int o = 0; o < 8; ++o)
                if ((inside_fine >> src[o]) & 1) p |= 1u << o;
            if (node_pattern(static_cast<std::uint8_t>(p)).pillowable) {
                best = s;
                best_pop = pop;
            }
        }
        HEXGEN_ASSERT(best != 0, "refining every coarse octant always makes a node pillowable");
        for (unsigned b = 0; b < ncand; ++b) {
            if (!((best >> b) & 1)) continue;
            const Index g = groups.group_of_leaf[n.coarse_leaf[cand[b]]];
            for (Index i = groups.offset[g]; i < groups.offset[g + 1]; ++i) out.push_back(groups.members[i]);
        }
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
}

HEXGEN_NAMESPACE_END
