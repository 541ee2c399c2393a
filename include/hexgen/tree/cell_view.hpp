// hexgen/tree/cell_view.hpp
// CellView: what a refinement criterion sees of one tree cell.
//
//   corners    the 8 world corners in VTK order (an affine parallelepiped)
//   level      refinement level (roots are 0)
//   size       mean world edge length
//   diagonal   longest of the 4 main diagonals (world length)
//   center     world centre
//   root       index of the root cell it descends from
// at(u,v,w) maps parametric coordinates in [0,1]^3 to world (trilinear, exact for the parallelepiped).
//
// CellSamples: distance values the tree evaluated for a cell, for criteria that declare they use them
// (concept SampledCriterion): |f| at the centre always, and the signed values at the 27-point stencil
// (corners, edge midpoints, face centres, centre) when the criterion's needs_samples() asked for them.
// The tree caches values by exact lattice key (a parent's 27 points are its children's corners) and
// evaluates each refinement level's new points as one batch of the field (Tree::refine).
#pragma once
#include <array>
#include <cstdint>
#include <type_traits>

#include "../core/types.hpp"

HEXGEN_NAMESPACE_BEGIN

struct CellView {
    std::array<Point, 8> corners;
    int level = 0;
    double size = 0.0;
    double diagonal = 0.0;
    Point center = Point::Zero();
    std::int32_t root = 0;

    /// World point at parametric coordinates (u,v,w) in [0,1]^3.
    Point at(double u, double v, double w) const {
        return corners[0] + u * (corners[1] - corners[0]) + v * (corners[3] - corners[0]) +
               w * (corners[4] - corners[0]);
    }
    /// Trilinear interpolation of 8 corner values (VTK order) at (u,v,w).
    static double interpolate(const std::array<double, 8>& f, double u, double v, double w) {
        const double a = f[0] * (1 - u) + f[1] * u, b = f[3] * (1 - u) + f[2] * u;
        const double c = f[4] * (1 - u) + f[5] * u, d = f[7] * (1 - u) + f[6] * u;
        return ((a * (1 - v) + b * v) * (1 - w)) + ((c * (1 - v) + d * v) * w);
    }
};

/// Distance samples of one cell (see the header comment). Stencil point (i,j,k), i,j,k in {0,1,2} (halves of
/// the parametric coordinates u,v,w), is value[i + 3j + 9k].
struct CellSamples {
    const void* field = nullptr;  ///< the field the values come from (a criterion uses them only if it is its own)
    double centre = 0.0;          ///< |f(centre)| (unsigned), valid when field != nullptr
    bool full = false;            ///< value[] holds the signed values at the 27 stencil points
    std::array<double, 27> value{};
    std::array<double, 27> grad_norm{};  ///< |grad f| at the stencil points (1 for unit_gradient_field), full only

    static constexpr int index(int i, int j, int k) { return i + 3 * j + 9 * k; }
    /// Signed values at the 8 corners in VTK order (full only).
    std::array<double, 8> corner_values() const {
        return {value[index(0, 0, 0)], value[index(2, 0, 0)], value[index(2, 2, 0)], value[index(0, 2, 0)],
                value[index(0, 0, 2)], value[index(2, 0, 2)], value[index(2, 2, 2)], value[index(0, 2, 2)]};
    }
};

/// True for fields whose gradient has unit length wherever it is defined (exact distance fields, e.g.
/// SurfaceIndex): the tree then evaluates no gradients for the error function. Opt in with a member
/// `static constexpr bool unit_gradient = true;` or a specialisation.
template <class F>
struct unit_gradient_field : std::bool_constant<requires { requires F::unit_gradient; }> {};
class SurfaceIndex;
template <>
struct unit_gradient_field<SurfaceIndex> : std::true_type {};

/// A refinement criterion: a callable that says whether a cell should be split.
template <class C>
concept Criterion = requires(const C& c, const CellView& v) {
    { c(v) } -> std::convertible_to<bool>;
};

/// A criterion that uses tree-evaluated samples of a distance field:
///   c.sample_source()          -> const Field*  the field to sample (see DistanceField, criteria.hpp)
///   c.needs_samples(v, d)      -> bool          whether the cell needs the 27-point values, given d = |f(centre)|
///   c(v, samples)              -> bool          the decision (must equal c(v) up to rounding)
/// Tree::refine provides the samples; calling c(v) alone still works (the criterion queries the field itself).
template <class C>
concept SampledCriterion = Criterion<C> && requires(const C& c, const CellView& v, const CellSamples& s, double d) {
    { c.sample_source() };
    { c.needs_samples(v, d) } -> std::convertible_to<bool>;
    { c(v, s) } -> std::convertible_to<bool>;
};

HEXGEN_NAMESPACE_END
