// hexgen/tree/cell_policy.hpp
// The CellPolicy concept: what a Tree<CellPolicy> needs from a kind of root cell, and RootCell, the
// integer parallelepiped every policy hands to the tree.
//
// A policy describes a conforming tessellation of a region by parallelepiped roots whose corners lie on an
// integer lattice (DESIGN.md §2):
//   world(lattice point y) = origin() + unit() * y
//   root r covers { corner + axes[0]*a + axes[1]*b + axes[2]*c : a,b,c in [0,1] }, axes right-handed (det > 0)
// Members a model must provide (const):
//   std::span<const RootCell> roots()      the roots (index = root id)
//   Point origin()                         world position of lattice point (0,0,0)
//   double unit()                          world length of one lattice unit
//   std::int32_t locate_root(const Point&) index of a root containing the world point, -1 if none
// Models: CubeCell (tree/cube_cell.hpp), RhombicCell (tree/rhombic_cell.hpp).
#pragma once
#include <array>
#include <concepts>
#include <cstdint>
#include <span>

#include "../core/types.hpp"

HEXGEN_NAMESPACE_BEGIN

using IVec3 = std::array<std::int64_t, 3>;

/// One root parallelepiped in lattice coordinates.
struct RootCell {
    IVec3 corner{};                   ///< lattice position of local (0,0,0), VTK corner 0
    std::array<IVec3, 3> axes{};      ///< the three edge vectors from corner 0 (right-handed)
};

template <class P>
concept CellPolicy = requires(const P& p, const Point& x) {
    { p.roots() } -> std::convertible_to<std::span<const RootCell>>;
    { p.origin() } -> std::convertible_to<Point>;
    { p.unit() } -> std::convertible_to<double>;
    { p.locate_root(x) } -> std::convertible_to<std::int32_t>;
};

HEXGEN_NAMESPACE_END
