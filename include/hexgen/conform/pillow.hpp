// hexgen/conform/pillow.hpp
// Coarse-side pillowing of the transition surface S of every level interface (paper §2.2, problem (2);
// shared/notes/two-refinement.md §4, "coarse-side copies").
//
// Input: a LeafMesh, its TransitionAnalysis (every node pillowable), the offset d as a fraction of the coarse
// edge. Output (PillowLayer):
//   corners      the leaves' corners after pillowing: a coarse leaf touching a transition node uses the copy
//                of that node made for its coarse component; fine leaves keep the original nodes
//   copy_points  positions of the copies (ids lm.num_vertices() + i): original + d * h * unit * n, n the
//                normalised sum of the distinct axis normals of the component's transition faces (pointing
//                into the coarse side); on the domain boundary n lies in the boundary plane
//   copy_of      the original vertex of each copy
// The gap between S and the copies is the pillow layer: one pillow hex per transition face (its face of 3x3
// fine nodes against the 4 copies), which two_refinement.hpp fills with the template. Every pillow hex has
// exactly one transition face; coarse leaves no longer touch fine ones.
#pragma once
#include <algorithm>
#include <vector>

#include "../core/parallel.hpp"
#include "transition_analysis.hpp"

HEXGEN_NAMESPACE_BEGIN

struct PillowLayer {
    std::vector<Hex> corners;
    std::vector<Point> copy_points;
    std::vector<Index> copy_of;
};

/// `reserve_hexes`: capacity to give `corners` (a caller that appends hexes to it avoids a reallocation).
inline PillowLayer pillow_coarse_side(const LeafMesh& lm, const TransitionAnalysis& A, double distance_fraction,
                                      int threads = 1, std::size_t reserve_hexes = 0) {
    PillowLayer P;
    P.corners.reserve(std::max(reserve_hexes, lm.hexes.size()));
    P.corners.assign(lm.hexes.begin(), lm.hexes.end());
    const std::size_t nn = A.nodes.size();
    std::vector<Index> first(nn + 1, 0);
    for (std::size_t i = 0; i < nn; ++i) {
        const NodePatternInfo& inf = A.nodes[i].info();
        if (!inf.pillowable) throw Error("conform: pillow asked for an unpillowable transition node", ErrorLocation{{}, -1, -1, A.nodes[i].vertex});
        first[i + 1] = first[i] + inf.num_components;
    }
    P.copy_points.resize(first[nn]);
    P.copy_of.resize(first[nn]);
    const Index base = lm.num_vertices();
    parallel_for(nn, threads, [&](std::size_t i) {
        const TransitionNode& n = A.nodes[i];
        const NodePatternInfo& inf = n.info();
        const double d = distance_fraction * static_cast<double>(std::int64_t{1} << (lm.max_level - n.level)) * lm.unit;
        for (int c = 0; c < inf.num_components; ++c) {
            Vec3 dir = Vec3::Zero();
            for (int k = 0; k < 3; ++k) {
                if ((inf.normals[c] >> (2 * k)) & 1) dir[k] += 1.0;
                if ((inf.normals[c] >> (2 * k + 1)) & 1) dir[k] -= 1.0;
            }
            HEXGEN_ASSERT(dir.squaredNorm() > 0.5, "pillowable component has a pillow direction");
            const Index id = first[i] + c;
            P.copy_points[id] = lm.points[n.vertex] + (d / dir.norm()) * dir;
            P.copy_of[id] = n.vertex;
            for (int o = 0; o < 8; ++o) {
                const Index leaf = n.coarse_leaf[o];
                if (leaf == invalid_index || inf.component[o] != c) continue;
                const int j = detail::corner_index(1 - (o & 1), 1 - ((o >> 1) & 1), 1 - ((o >> 2) & 1));
                HEXGEN_ASSERT(P.corners[leaf][j] == n.vertex, "coarse leaf corner at the transition node");
                P.corners[leaf][j] = base + id;
            }
        }
    }, 256);
    return P;
}

HEXGEN_NAMESPACE_END
