// hexgen/conform/two_refinement_template.hpp
// The 2-refinement transition template as constexpr data: one quarter of the block template of
// shared/notes/two-refinement.md §3.2, i.e. the 7 hexes that replace one pillow hex (one transition element
// with exactly one transition face after pillowing).
//
// Reference frame of a quarter (X, Y, Z in [0,1]):
//   Z = 0 the transition face (fine side: 3x3 fine nodes, 2x2 fine quads), Z = 1 the pillow's coarse side
//   (the 4 coarse-side copies); (X, Y) = (0, 0) is the corner of the transition face that is a corner of its
//   2x2 group ("macro face"), (1, 1) the centre of the macro face; X is the pair direction of the block.
// The block of four quarters is the quarter mirrored in X -> 2 - X and Y -> 2 - Y. Every side of the block
// (X = 0 and Y = 0 of each quarter) carries the same 2D pair pattern: one node at mid height in the middle of
// each pillow side face and one at mid height on the vertical pillow edge at the middle of the macro edge,
// so blocks match whatever their pair direction or mirroring. Nodes on X = 1 / Y = 1 are shared with the
// mirrored quarters of the same block.
// Derivation (note §3.1): pair template = corner template (Y,Z section) swept by the 2D pair template in X;
// the quarter is its X <= 1 half (the 2D pair template is symmetric about x = 1). The 23 nodes are the 7
// nodes (f0 f1 f2 A B T0 T1) of the 2D half pattern on the three layers Y = 0 (".0"), Y = 1/2 (".a"),
// Y = 1 (".1"), plus U0, U1 on the coarse side at Y = 1.
// Positions: `canonical` is the construction; `tuned` moves only nodes that are not on the block's side
// faces (the note's Nelder-Mead variant), so tuned and canonical blocks still match; the RD path uses it.
// `octree` (the octree path, ConformOptions::tuned_template) is a max-min of the scaled Jacobian of the
// octree conform output before any smoothing (Nelder-Mead over the 14 free coordinates below, pillow offset
// 1/2 coarse edge, over all 512 embedded 2x2x2 configurations of tests/conform and 60 random 4-level
// forests; objective: minimum scaled Jacobian up to 0.204, then the mean over the pillowed and template
// hexes): worst hex 0.139 (tuned) -> 0.204, mean of those hexes 0.48. It also moves the side-face pattern,
// the same way on every side face, so blocks still match each other whatever their pair direction or
// mirroring (the pattern in face coordinates (s, Z), s from the macro corner: (0.4669, 0.2162) and
// (1, 0.3545) and their mirror images, i.e. A.0 / T0.a and B.0 / T0.1 agree), but no longer match
// `canonical` or `tuned` blocks (one table per mesh). Nodes on X = 1 / Y = 1 stay on those mirror planes.
// Each node has a kind saying how it is shared (see TemplateNodeKind).
#pragma once
#include <array>
#include <cstdint>

#include "../core/config.hpp"

HEXGEN_NAMESPACE_BEGIN

enum class TemplateNodeKind : std::uint8_t {
    Fine,      ///< a fine node of the transition face: a, b = fine grid index 0..2 along X, Y
    Copy,      ///< a coarse-side copy of a face corner: a, b = 0..1 along X, Y
    Vertical,  ///< on the pillow edge from the face corner (a, b) (0..1) to its copy; `slot` numbers nodes on it
    Side,      ///< inside a pillow side face; `edge` = 0: Y = 0, 1: X = 1, 2: Y = 1, 3: X = 0; `slot` numbers them
    Interior   ///< private to this quarter
};

struct TemplateNode {
    TemplateNodeKind kind;
    std::int8_t a, b;     ///< grid index (Fine, Copy, Vertical)
    std::int8_t edge;     ///< Side: which face edge
    std::int8_t slot;     ///< Vertical / Side: index among the nodes of the same edge / face
    std::array<double, 3> canonical;
    std::array<double, 3> tuned;   ///< the note's tuned block (RD path)
    std::array<double, 3> octree;  ///< the octree path's positions (see the header comment)
};

namespace two_refinement_template {

using K = TemplateNodeKind;
inline constexpr int num_nodes = 23;
inline constexpr int num_hexes = 7;

// clang-format off
inline constexpr std::array<TemplateNode, num_nodes> nodes{{
    // layer .0 (Y = 0): the block side face
    {K::Fine,     0, 0, -1, 0, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}},      //  0 f0.0
    {K::Fine,     1, 0, -1, 0, {0.5, 0.0, 0.0}, {0.5, 0.0, 0.0}, {0.5, 0.0, 0.0}},      //  1 f1.0
    {K::Fine,     2, 0, -1, 0, {1.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, {1.0, 0.0, 0.0}},      //  2 f2.0
    {K::Side,    -1,-1,  0, 0, {0.5, 0.0, 0.5}, {0.5, 0.0, 0.5}, {0.4669, 0.0, 0.2162}},      //  3 A.0
    {K::Vertical, 1, 0, -1, 0, {1.0, 0.0, 0.5}, {1.0, 0.0, 0.5}, {1.0, 0.0, 0.3545}},      //  4 B.0
    {K::Copy,     0, 0, -1, 0, {0.0, 0.0, 1.0}, {0.0, 0.0, 1.0}, {0.0, 0.0, 1.0}},      //  5 T0.0
    {K::Copy,     1, 0, -1, 0, {1.0, 0.0, 1.0}, {1.0, 0.0, 1.0}, {1.0, 0.0, 1.0}},      //  6 T1.0
    // layer .a (Y = 1/2)
    {K::Fine,     0, 1, -1, 0, {0.0, 0.5, 0.0}, {0.0, 0.5, 0.0}, {0.0, 0.5, 0.0}},      //  7 f0.a
    {K::Fine,     1, 1, -1, 0, {0.5, 0.5, 0.0}, {0.5, 0.5, 0.0}, {0.5, 0.5, 0.0}},      //  8 f1.a
    {K::Fine,     2, 1, -1, 0, {1.0, 0.5, 0.0}, {1.0, 0.5, 0.0}, {1.0, 0.5, 0.0}},      //  9 f2.a
    {K::Interior,-1,-1, -1, 0, {0.5, 0.5, 0.25}, {0.5, 0.485, 0.105}, {0.4913, 0.4572, 0.1273}}, // 10 A.a
    {K::Side,    -1,-1,  1, 0, {1.0, 0.5, 0.25}, {1.0, 0.485, 0.105}, {1.0, 0.4516, 0.4561}}, // 11 B.a
    {K::Side,    -1,-1,  3, 0, {0.0, 0.5, 0.5}, {0.0, 0.5, 0.5}, {0.0, 0.4669, 0.2162}},      // 12 T0.a
    {K::Side,    -1,-1,  1, 1, {1.0, 0.5, 0.5}, {1.0, 0.4, 0.7}, {1.0, 0.5387, 0.6356}},      // 13 T1.a
    // layer .1 (Y = 1): the mirror plane of the block
    {K::Fine,     0, 2, -1, 0, {0.0, 1.0, 0.0}, {0.0, 1.0, 0.0}, {0.0, 1.0, 0.0}},      // 14 f0.1
    {K::Fine,     1, 2, -1, 0, {0.5, 1.0, 0.0}, {0.5, 1.0, 0.0}, {0.5, 1.0, 0.0}},      // 15 f1.1
    {K::Fine,     2, 2, -1, 0, {1.0, 1.0, 0.0}, {1.0, 1.0, 0.0}, {1.0, 1.0, 0.0}},      // 16 f2.1
    {K::Side,    -1,-1,  2, 0, {0.5, 1.0, 0.25}, {0.5, 1.0, 0.12}, {0.4842, 1.0, 0.15}},    // 17 A.1
    {K::Vertical, 1, 1, -1, 0, {1.0, 1.0, 0.25}, {1.0, 1.0, 0.12}, {1.0, 1.0, 0.2771}},    // 18 B.1
    {K::Vertical, 0, 1, -1, 0, {0.0, 1.0, 0.5}, {0.0, 1.0, 0.5}, {0.0, 1.0, 0.3545}},      // 19 T0.1
    {K::Vertical, 1, 1, -1, 1, {1.0, 1.0, 0.5}, {1.0, 1.0, 0.8}, {1.0, 1.0, 0.7508}},      // 20 T1.1
    {K::Copy,     0, 1, -1, 0, {0.0, 1.0, 1.0}, {0.0, 1.0, 1.0}, {0.0, 1.0, 1.0}},      // 21 U0
    {K::Copy,     1, 1, -1, 0, {1.0, 1.0, 1.0}, {1.0, 1.0, 1.0}, {1.0, 1.0, 1.0}},      // 22 U1
}};

/// The 7 hexes in VTK order, positive in the reference frame. Rows 0-2: the corner-template quad QA swept
/// by the 2D quads [f0 f1 A T0], [f1 f2 B A], [T0 A B T1]; rows 3-5: quad QB swept the same way; row 6: quad
/// QC swept from X = 0 to X = 1.
inline constexpr std::array<std::array<std::int8_t, 8>, num_hexes> hexes{{
    {7, 8, 10, 12, 0, 1, 3, 5},
    {8, 9, 11, 10, 1, 2, 4, 3},
    {12, 10, 11, 13, 5, 3, 4, 6},
    {14, 15, 17, 19, 7, 8, 10, 12},
    {15, 16, 18, 17, 8, 9, 11, 10},
    {19, 17, 18, 20, 12, 10, 11, 13},
    {12, 19, 21, 5, 13, 20, 22, 6},
}};
// clang-format on

}  // namespace two_refinement_template

HEXGEN_NAMESPACE_END
