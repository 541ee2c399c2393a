// hexgen/quality/scaled_jacobian.hpp
// Verdict's hexahedron scaled Jacobian, corner by corner.
//
// Input: the 8 corners of a hex in VTK order. For each corner c the three edge vectors to its
// neighbours (hex_topology::corner_neighbors, right-handed) are normalised and their determinant taken;
// the ninth sample is the centre, with the three principal axes
//   X1 = (P1-P0)+(P2-P3)+(P5-P4)+(P6-P7), X2 = (P3-P0)+(P2-P1)+(P7-P4)+(P6-P5), X3 = (P4-P0)+(P5-P1)+(P6-P2)+(P7-P3).
// The scaled Jacobian is the minimum of the nine: 1 for a cube (and any parallelepiped with orthogonal
// edges), <= 0 for an inverted hex. A hex with a zero-length edge or principal axis is *degenerate*:
// HexJacobian::degenerate is set and scaled_jacobian is 0 (never Verdict's 1e30).
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "../core/hex_topology.hpp"
#include "../core/types.hpp"

HEXGEN_NAMESPACE_BEGIN

struct HexJacobian {
    double scaled_jacobian = 0.0;  ///< min over the 8 corners and the centre
    double min_jacobian = 0.0;     ///< min unnormalised corner/centre determinant (centre one divided by 64)
    bool degenerate = false;       ///< a zero-length edge or principal axis
};

namespace detail {
inline constexpr double degenerate_length_sq = 1e-300;
inline double normalized_det(const Vec3& a, const Vec3& b, const Vec3& c, bool& degenerate) {
    const double la = a.squaredNorm(), lb = b.squaredNorm(), lc = c.squaredNorm();
    if (la <= degenerate_length_sq || lb <= degenerate_length_sq || lc <= degenerate_length_sq) {
        degenerate = true;
        return 0.0;
    }
    return a.dot(b.cross(c)) / std::sqrt(la * lb * lc);
}
}  // namespace detail

/// Scaled Jacobian (Verdict definition), minimum Jacobian and degeneracy of one hex.
inline HexJacobian hex_jacobian(const std::array<Point, 8>& P) {
    HexJacobian r;
    double sj = 1.0, jmin = std::numeric_limits<double>::infinity();
    for (int c = 0; c < 8; ++c) {
        const auto& n = hex_topology::corner_neighbors[c];
        const Vec3 a = P[n[0]] - P[c], b = P[n[1]] - P[c], d = P[n[2]] - P[c];
        jmin = std::min(jmin, a.dot(b.cross(d)));
        sj = std::min(sj, detail::normalized_det(a, b, d, r.degenerate));
    }
    const Vec3 x1 = (P[1] - P[0]) + (P[2] - P[3]) + (P[5] - P[4]) + (P[6] - P[7]);
    const Vec3 x2 = (P[3] - P[0]) + (P[2] - P[1]) + (P[7] - P[4]) + (P[6] - P[5]);
    const Vec3 x3 = (P[4] - P[0]) + (P[5] - P[1]) + (P[6] - P[2]) + (P[7] - P[3]);
    jmin = std::min(jmin, x1.dot(x2.cross(x3)) / 64.0);
    sj = std::min(sj, detail::normalized_det(x1, x2, x3, r.degenerate));
    r.scaled_jacobian = r.degenerate ? 0.0 : sj;
    r.min_jacobian = jmin;
    return r;
}

/// Scaled Jacobian of one hex (0 for a degenerate hex; use hex_jacobian to tell the two apart).
inline double scaled_jacobian(const std::array<Point, 8>& corners) { return hex_jacobian(corners).scaled_jacobian; }

HEXGEN_NAMESPACE_END
