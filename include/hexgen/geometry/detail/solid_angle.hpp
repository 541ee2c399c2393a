// hexgen/geometry/detail/solid_angle.hpp
// Signed solid angle of a triangle seen from a point (Van Oosterom & Strackee 1983).
//
// triangle_solid_angle(q, a, b, c) in [-2 pi, 2 pi]: positive when q lies behind the triangle, i.e. on the
// side opposite to its normal (b - a) x (c - a). Summed over an outward closed surface and divided by 4 pi it
// is the winding number: 1 inside, 0 outside. Zero for q in the plane of the triangle (outside it).
#pragma once
#include <cmath>

#include "../../core/types.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail {

inline double triangle_solid_angle(const Point& q, const Point& A, const Point& B, const Point& C) {
    const Vec3 a = A - q, b = B - q, c = C - q;
    const double la = a.norm(), lb = b.norm(), lc = c.norm();
    const double det = a.dot(b.cross(c));
    const double den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
    return 2.0 * std::atan2(det, den);
}

inline constexpr double inv_four_pi = 0.07957747154594767;  // 1 / (4 pi)

}  // namespace detail
HEXGEN_NAMESPACE_END
