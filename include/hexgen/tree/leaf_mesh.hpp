// hexgen/tree/leaf_mesh.hpp
// LeafMesh: the leaves of a Tree<CellPolicy> as a (non-conforming) hex mesh with exact integer keys.
//
// This is the hand-over from the tree stage to the conform stage, shared by both cell policies:
//   keys[v]     exact integer coordinates of vertex v at the finest scale: points[v] = origin + unit * keys[v].
//               For the octree, keys are grid coordinates in units of the finest edge; for the RD tree they
//               are FCC-lattice coordinates (root rhombohedra have integer corners) times 2^max_level.
//               Every cell is an affine parallelepiped split at midpoints, so the midpoint of an edge, the
//               centre of a face and the centre of a cell all have exact keys ((ka+kb)/2, ...): hanging nodes
//               and neighbour relations are found exactly, by hashing keys.
//   hexes[c]    the 8 vertices of leaf c in VTK order, positive (right-handed).
//   level[c]    refinement level of leaf c (roots are level 0).
//   leaf[c]     the tree's handle of leaf c, to ask the tree to split it (valid until the tree changes).
//   parent[c]   an id of leaf c's parent cell, equal for the 8 siblings and unique in the tree (-1 for a root).
//   root[c]     index of the root cell leaf c descends from.
// Vertices are those of the leaves' corners only: a hanging node (a fine corner in the middle of a coarse
// edge or face) is a vertex of the fine leaves and not of the coarse one.
#pragma once
#include <cstdint>
#include <vector>

#include "../core/hex_mesh.hpp"
#include "../core/types.hpp"

HEXGEN_NAMESPACE_BEGIN

using GridKey = std::array<std::int64_t, 3>;

struct LeafMesh {
    int max_level = 0;             ///< keys are at the scale of this level
    Point origin = Point::Zero();  ///< world position of key (0,0,0)
    double unit = 1.0;             ///< world length of one key unit
    std::vector<GridKey> keys;
    std::vector<Point> points;
    std::vector<Hex> hexes;
    std::vector<std::int8_t> level;
    std::vector<std::int32_t> leaf;
    std::vector<std::int64_t> parent;
    std::vector<std::int32_t> root;

    Index num_vertices() const { return static_cast<Index>(keys.size()); }
    Index num_leaves() const { return static_cast<Index>(hexes.size()); }
};

/// LeafCells: the leaves as cells only, without welding their corners into shared vertices: for work that
/// needs each leaf's position and level but no vertex ids (the conform stage's refinement closure decides all
/// its splits on these before the one leaf_mesh() of the final tree). Same leaf order as LeafMesh.
///   corner[c]   key of corner 0 of leaf c (the min corner of an octree cell), at the scale of max_level
///   level[c]    refinement level of leaf c;   leaf[c]  the tree's handle of leaf c (as LeafMesh::leaf)
///   axis_cubes  true when every leaf is an axis-aligned cube whose corner k is corner[c] + 2^(max_level -
///               level[c]) * (corner k's 0/1 coordinates) (octree cells); false for the RD tree
struct LeafCells {
    int max_level = 0;
    std::vector<GridKey> corner;
    std::vector<std::int8_t> level;
    std::vector<std::int32_t> leaf;
    bool axis_cubes = true;

    Index num_leaves() const { return static_cast<Index>(corner.size()); }
    std::int64_t edge(Index c) const { return std::int64_t{1} << (max_level - level[c]); }
};

/// The LeafCells of a leaf mesh (for trees that only provide leaf_mesh()).
inline LeafCells leaf_cells(const LeafMesh& lm) {
    LeafCells lc;
    lc.max_level = lm.max_level;
    const Index n = lm.num_leaves();
    lc.corner.resize(n);
    lc.level = lm.level;
    lc.leaf = lm.leaf;
    for (Index c = 0; c < n; ++c) {
        const GridKey& k0 = lm.keys[lm.hexes[c][0]];
        lc.corner[c] = k0;
        const std::int64_t h = std::int64_t{1} << (lm.max_level - lm.level[c]);
        constexpr int axis_corner[3] = {1, 3, 4};  // VTK corners 100, 010, 001
        for (int a = 0; a < 3 && lc.axis_cubes; ++a) {
            const GridKey& k = lm.keys[lm.hexes[c][axis_corner[a]]];
            for (int d = 0; d < 3; ++d)
                if (k[d] - k0[d] != (d == a ? h : 0)) lc.axis_cubes = false;
        }
    }
    return lc;
}

HEXGEN_NAMESPACE_END
