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
#pragma once
#include <array>
#include <cstdint>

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

/// A refinement criterion: a callable that says whether a cell should be split.
template <class C>
concept Criterion = requires(const C& c, const CellView& v) {
    { c(v) } -> std::convertible_to<bool>;
};

HEXGEN_NAMESPACE_END
