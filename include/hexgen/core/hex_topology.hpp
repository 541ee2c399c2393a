// hexgen/core/hex_topology.hpp
// Topology tables of the hexahedron in VTK corner order (also Gmsh, Abaqus C3D8, Exodus HEX8, MEDIT):
//
//        7-------6        corners: 0=(0,0,0) 1=(1,0,0) 2=(1,1,0) 3=(0,1,0)
//       /|      /|                 4=(0,0,1) 5=(1,0,1) 6=(1,1,1) 7=(0,1,1)
//      4-------5 |
//      | 3-----|-2        faces are numbered as Abaqus S1..S6 (face f is "S(f+1)") and their corners
//      |/      |/         are listed counter-clockwise seen from outside (outward normal by the
//      0-------1          right-hand rule).
#pragma once
#include <array>

#include "config.hpp"

HEXGEN_NAMESPACE_BEGIN

namespace hex_topology {

/// Parametric coordinates of the 8 corners.
inline constexpr std::array<std::array<int, 3>, 8> corner_coords{{
    {0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}}};

/// The 6 faces, outward, in Abaqus S1..S6 order:
/// S1 z=0, S2 z=1, S3 y=0, S4 x=1, S5 y=1, S6 x=0.
inline constexpr std::array<std::array<int, 4>, 6> faces{{
    {0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}}};

/// The 12 edges (corner pairs): 4 along x, 4 along y... in VTK edge order.
inline constexpr std::array<std::array<int, 2>, 12> edges{{
    {0, 1}, {1, 2}, {3, 2}, {0, 3}, {4, 5}, {5, 6}, {7, 6}, {4, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}}};

/// For each corner, its three edge neighbours in right-handed order (so det[e1,e2,e3] > 0 for a
/// positive hex). Used by the corner Jacobians.
inline constexpr std::array<std::array<int, 3>, 8> corner_neighbors{{
    {1, 3, 4}, {2, 0, 5}, {3, 1, 6}, {0, 2, 7}, {7, 5, 0}, {4, 6, 1}, {5, 7, 2}, {6, 4, 3}}};

}  // namespace hex_topology

HEXGEN_NAMESPACE_END
