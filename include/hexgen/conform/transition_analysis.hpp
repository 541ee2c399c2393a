// hexgen/conform/transition_analysis.hpp
// Exact analysis of the level interfaces of a strongly balanced octree leaf mesh (paper §2.2 / §3 terms).
//
// Input: a LeafMesh of axis-aligned cube leaves (CubeCell: corner 0 = min key, corner 6 = max key) whose
// roots tile a box of the key grid. Everything is decided on the exact integer keys (hash maps keyed by
// GridKey), never on coordinates.
// Output (TransitionAnalysis):
//   faces      transition faces: a face of a level-i leaf (the transition element) covered by four
//              level-(i+1) leaf faces
//   nodes      transition nodes: the corners of transition faces, each with its interface level and the
//              refined/unrefined pattern of the eight level-i octants around it (octants outside the domain
//              are mirrored into it, so nodes on the domain boundary are classified like interior ones)
//   interfaces per level i (coarse level i, fine level i+1): counts of transition faces, elements, nodes,
//              non-manifold nodes, twisted ("screw") nodes and nodes the coarse-side pillow cannot handle
// Throws hexgen::Error when the leaves are not strongly balanced or do not tile a box.
#pragma once
#include <algorithm>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "../core/error.hpp"
#include "../core/hex_topology.hpp"
#include "../core/parallel.hpp"
#include "../tree/leaf_mesh.hpp"
#include "detail/key_map.hpp"
#include "node_patterns.hpp"

HEXGEN_NAMESPACE_BEGIN

/// A face of a coarse leaf against four finer faces.
struct TransitionFace {
    Index leaf = invalid_index;  ///< the transition element (LeafMesh cell index)
    std::int8_t face = -1;       ///< its local face 0..5 (hex_topology::faces order)
    std::int8_t level = -1;      ///< the leaf's level = the interface's coarse level
};

/// A corner of a transition face.
struct TransitionNode {
    Index vertex = invalid_index;           ///< LeafMesh vertex
    std::int8_t level = -1;                 ///< coarse level of its interface
    std::uint8_t pattern = 0;               ///< bit o: octant o (x | y<<1 | z<<2, 1 = + side) is refined
    std::uint8_t mirrored = 0;              ///< bit o: octant o lies outside the domain (state mirrored)
    std::array<Index, 8> coarse_leaf{};     ///< the level-i leaf filling octant o, invalid_index otherwise
    const NodePatternInfo& info() const { return node_pattern(pattern); }
};

/// Counts for one level interface.
struct InterfaceSummary {
    int level = 0;                  ///< coarse level i (fine level i + 1)
    Index transition_faces = 0;
    Index transition_elements = 0;  ///< distinct leaves with at least one transition face
    Index transition_nodes = 0;
    Index non_manifold_nodes = 0;
    Index twisted_nodes = 0;        ///< manifold but no straight pillow edge
    Index unpillowable_nodes = 0;   ///< need more refinement before the coarse-side pillow
};

struct TransitionAnalysis {
    std::vector<TransitionFace> faces;
    std::vector<TransitionNode> nodes;
    std::vector<InterfaceSummary> interfaces;  ///< only levels that have transition faces
    std::vector<Index> node_of_vertex;         ///< LeafMesh vertex -> index in nodes, or invalid_index
    GridKey domain_lo{}, domain_hi{};          ///< key box tiled by the roots
};

namespace detail {

struct CellKey {
    std::int64_t x = 0, y = 0, z = 0, level = -1;
    bool operator==(const CellKey& o) const { return x == o.x && y == o.y && z == o.z && level == o.level; }
};

/// Axis and outward sign of each local face (hex_topology::faces order: z-, z+, y-, x+, y+, x-).
inline constexpr std::array<int, 6> face_axis{2, 2, 1, 0, 1, 0};
inline constexpr std::array<int, 6> face_sign{-1, 1, -1, 1, 1, -1};

/// VTK corner index of the corner with parametric coordinates (x, y, z) in {0,1}.
constexpr int corner_index(int x, int y, int z) {
    constexpr int t[2][2][2] = {{{0, 4}, {3, 7}}, {{1, 5}, {2, 6}}};
    return t[x][y][z];
}

/// The lowest (low = true) or highest corner key of the leaf mesh's vertices, per axis ({0,0,0} when empty).
inline GridKey leaf_key_box(const LeafMesh& lm, bool low) {
    GridKey b = low ? GridKey{INT64_MAX, INT64_MAX, INT64_MAX} : GridKey{INT64_MIN, INT64_MIN, INT64_MIN};
    for (const GridKey& k : lm.keys)
        for (int a = 0; a < 3; ++a) b[a] = low ? std::min(b[a], k[a]) : std::max(b[a], k[a]);
    if (lm.keys.empty()) b = GridKey{0, 0, 0};
    return b;
}

/// Hash lookups shared by the analysis, the pairing rule and the pillow: vertex by key, leaf by
/// (min corner, level), and the key box of the domain. Keys are packed into one 64-bit word when the key box
/// allows it (detail::GridCellMap).
struct LeafIndex {
    GridKey lo{}, hi{};
    int max_level = 0;
    GridCellMap<> vertex_of_key;
    GridCellMap<> leaf_of_cell;

    /// Builds both maps; with threads != 1 the vertex map and the cell map are built at the same time.
    explicit LeafIndex(const LeafMesh& lm, int threads = 1)
        : lo(leaf_key_box(lm, true)), hi(leaf_key_box(lm, false)), max_level(lm.max_level),
          vertex_of_key(lo, hi, lm.keys.size(), false), leaf_of_cell(lo, hi, lm.hexes.size(), true) {
        parallel_for(2, threads, [&](std::size_t task) {
            if (task == 0) {
                for (Index v = 0; v < lm.num_vertices(); ++v) vertex_of_key.insert(lm.keys[v], 0, v);
                return;
            }
            for (Index c = 0; c < lm.num_leaves(); ++c) {
                const GridKey& m = lm.keys[lm.hexes[c][0]];
                const GridKey& M = lm.keys[lm.hexes[c][6]];
                const std::int64_t h = cell_size(lm.level[c]);
                if (M[0] - m[0] != h || M[1] - m[1] != h || M[2] - m[2] != h)
                    throw Error("conform: leaf is not an axis-aligned cube of its level's size (octree cells expected)",
                                ErrorLocation{{}, -1, -1, c});
                leaf_of_cell.insert(m, lm.level[c], c);
            }
        }, 1);
    }
    std::int64_t cell_size(int level) const { return std::int64_t{1} << (max_level - level); }
    Index leaf_at(const GridKey& min_corner, int level) const { return leaf_of_cell.find(min_corner, level); }
    Index vertex_at(const GridKey& k) const { return vertex_of_key.find(k); }
    bool inside(const GridKey& min_corner, std::int64_t h) const {
        for (int a = 0; a < 3; ++a)
            if (min_corner[a] < lo[a] || min_corner[a] + h > hi[a]) return false;
        return true;
    }
};

/// Pattern of the 8 level-`level` octants around the node with key K (mirrored at the domain boundary).
inline void node_octants(const LeafIndex& ix, const GridKey& K, int level, TransitionNode& node) {
    const std::int64_t h = ix.cell_size(level);
    node.pattern = 0;
    node.mirrored = 0;
    std::array<std::int8_t, 8> state{};  // 1 fine, 0 coarse, -1 outside
    for (int o = 0; o < 8; ++o) {
        GridKey m{};
        for (int a = 0; a < 3; ++a) m[a] = K[a] + (((o >> a) & 1) ? 0 : -h);
        node.coarse_leaf[o] = invalid_index;
        if (!ix.inside(m, h)) {
            state[o] = -1;
            continue;
        }
        const Index c = ix.leaf_at(m, level);
        if (c != invalid_index) {
            state[o] = 0;
            node.coarse_leaf[o] = c;
            continue;
        }
        const GridKey centre{m[0] + h / 2, m[1] + h / 2, m[2] + h / 2};
        if (ix.vertex_at(centre) == invalid_index)
            throw Error("conform: leaves are not strongly (vertex) balanced around key (" + std::to_string(K[0]) + "," +
                        std::to_string(K[1]) + "," + std::to_string(K[2]) + ")");
        state[o] = 1;
    }
    for (int o = 0; o < 8; ++o) {
        int src = o;
        if (state[o] < 0) {
            node.mirrored |= static_cast<std::uint8_t>(1u << o);
            for (int a = 0; a < 3; ++a) {
                GridKey m{};
                for (int b = 0; b < 3; ++b) m[b] = K[b] + (((o >> b) & 1) ? 0 : -h);
                if (m[a] < ix.lo[a] || m[a] + h > ix.hi[a]) src ^= 1 << a;
            }
            if (state[src] < 0) throw Error("conform: domain too thin for the mirror rule at a boundary node");
        }
        if (state[src] == 1) node.pattern |= static_cast<std::uint8_t>(1u << o);
    }
}

}  // namespace detail

/// Transition faces and nodes of every level interface. `threads` as in parallel_for.
inline TransitionAnalysis analyze_transitions(const LeafMesh& lm, const detail::LeafIndex& ix, int threads = 1) {
    TransitionAnalysis A;
    A.domain_lo = ix.lo;
    A.domain_hi = ix.hi;
    const Index nc = lm.num_leaves();
    std::vector<std::uint8_t> face_mask(nc, 0);
    parallel_for(static_cast<std::size_t>(nc), threads, [&](std::size_t ci) {
        const Index c = static_cast<Index>(ci);
        const int l = lm.level[c];
        if (l >= lm.max_level) return;
        const std::int64_t h = ix.cell_size(l);
        const GridKey& m = lm.keys[lm.hexes[c][0]];
        std::uint8_t mask = 0;
        for (int f = 0; f < 6; ++f) {
            const int k = detail::face_axis[f];
            GridKey q{m[0] + h / 2, m[1] + h / 2, m[2] + h / 2};
            q[k] = m[k] + (detail::face_sign[f] > 0 ? h : 0);
            if (ix.vertex_at(q) != invalid_index) mask |= static_cast<std::uint8_t>(1u << f);
        }
        face_mask[c] = mask;
    });
    A.node_of_vertex.assign(lm.num_vertices(), invalid_index);
    int top = -1;
    for (Index c = 0; c < nc; ++c) {
        if (!face_mask[c]) continue;
        top = std::max<int>(top, lm.level[c]);
        for (int f = 0; f < 6; ++f) {
            if (!((face_mask[c] >> f) & 1)) continue;
            A.faces.push_back({c, static_cast<std::int8_t>(f), lm.level[c]});
            for (int j = 0; j < 4; ++j) {
                const Index v = lm.hexes[c][hex_topology::faces[f][j]];
                Index& slot = A.node_of_vertex[v];
                if (slot == invalid_index) {
                    slot = static_cast<Index>(A.nodes.size());
                    TransitionNode n;
                    n.vertex = v;
                    n.level = lm.level[c];
                    A.nodes.push_back(n);
                } else if (A.nodes[slot].level != lm.level[c]) {
                    throw Error("conform: a node lies on two level interfaces: leaves are not strongly balanced",
                                ErrorLocation{{}, -1, -1, c});
                }
            }
        }
    }
    parallel_for(A.nodes.size(), threads, [&](std::size_t i) {
        TransitionNode& n = A.nodes[i];
        detail::node_octants(ix, lm.keys[n.vertex], n.level, n);
    });
    std::vector<InterfaceSummary> per(static_cast<std::size_t>(top + 1));
    for (int l = 0; l <= top; ++l) per[l].level = l;
    std::vector<std::uint8_t> seen(nc, 0);
    for (const TransitionFace& t : A.faces) {
        ++per[t.level].transition_faces;
        if (!seen[t.leaf]) {
            seen[t.leaf] = 1;
            ++per[t.level].transition_elements;
        }
    }
    for (const TransitionNode& n : A.nodes) {
        InterfaceSummary& s = per[n.level];
        const NodePatternInfo& inf = n.info();
        ++s.transition_nodes;
        if (!inf.manifold) ++s.non_manifold_nodes;
        if (inf.manifold && !inf.pillowable) ++s.twisted_nodes;
        if (!inf.pillowable) ++s.unpillowable_nodes;
    }
    for (auto& s : per)
        if (s.transition_faces) A.interfaces.push_back(s);
    return A;
}

/// Convenience overload that builds the hash index itself.
inline TransitionAnalysis analyze_transitions(const LeafMesh& lm, int threads = 1) {
    const detail::LeafIndex ix(lm);
    return analyze_transitions(lm, ix, threads);
}

HEXGEN_NAMESPACE_END
