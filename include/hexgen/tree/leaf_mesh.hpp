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

HEXGEN_NAMESPACE_END
