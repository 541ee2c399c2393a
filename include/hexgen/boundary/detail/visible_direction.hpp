// Private helper of buffer_layer.hpp: a direction that "sees" every face around a boundary vertex.
//
//   visible_direction(normals, preferred) -> unit d
// normals: the unit corner normals of the boundary quads at a vertex (cross product of the quad's two edges
// at the vertex, outward). A buffer hex on quad q stays positive, when its top corners move only a little
// from the core along d, exactly when d . n > 0 for the corner normal n of q at each corner; so the blending
// fallback needs a d with min_i d . n_i > 0. Returns `preferred` unchanged (the caller passes a unit vector)
// when it already has min_i d . n_i >= min_dot_wanted; else the unit d maximising min_i d . n_i. The maximiser has at most three active
// constraints, so it is one of: a normal n_i, the bisector of two (n_i + n_j), or the equal-angle direction
// of three (N^-1 1); all are tried. When no candidate is positive the best one is returned anyway (the
// caller's check decides; nothing can do better with a straight offset).
#pragma once
#include <algorithm>
#include <span>

#include <Eigen/Dense>

#include "../../core/types.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail {

inline double min_dot(std::span<const Vec3> n, const Vec3& d) {
    double m = 2.0;
    for (const Vec3& x : n) m = std::min(m, d.dot(x));
    return m;
}

inline Vec3 visible_direction(std::span<const Vec3> n, const Vec3& preferred, double min_dot_wanted = 1e-3) {
    const double pl = preferred.norm();
    const Vec3 p = pl > 0 ? Vec3(preferred / pl) : Vec3::Zero();
    if (n.empty()) return p;
    double best = pl > 0 ? min_dot(n, p) : -3.0;
    if (best >= min_dot_wanted) return preferred;
    Vec3 bd = p;
    auto consider = [&](const Vec3& c) {
        const double l = c.norm();
        if (!(l > 1e-12)) return;
        const Vec3 d = c / l;
        const double q = min_dot(n, d);
        if (q > best + 1e-12) best = q, bd = d;
    };
    const std::size_t k = n.size();
    for (std::size_t i = 0; i < k; ++i) {
        consider(n[i]);
        for (std::size_t j = i + 1; j < k; ++j) {
            consider(n[i] + n[j]);
            for (std::size_t l = j + 1; l < k; ++l) {
                Eigen::Matrix3d M;
                M.row(0) = n[i].transpose();
                M.row(1) = n[j].transpose();
                M.row(2) = n[l].transpose();
                if (std::abs(M.determinant()) > 1e-9) consider(M.inverse() * Vec3::Ones());
            }
        }
    }
    return bd;
}

}  // namespace detail
HEXGEN_NAMESPACE_END
