// hexgen/boundary/local_thickness.hpp
// Local thickness of the solid a closed surface bounds, per triangle: the radius of the inner medial ball
// touching the triangle's centroid, found by the shrinking-ball iteration (Ma, Bae, Choi 2012) with closest-
// point queries only. The thickness of a thin part (ear, finger, wall, slab, handle) is about twice that radius.
//
// Input:  a surface object with closest_point(p) (.point, .triangle, .distance), triangle_normal(t) (outward
//         unit normal) and surface() (the triangles), e.g. geometry/SurfaceIndex; LocalThicknessOptions.
// Output: LocalThickness { std::vector<double> radius (per triangle; +inf where no thin part was found or the
//         triangle is unused); double min_radius; Index thin_triangles }.
//
// Shrinking ball at a surface point p with inward normal n: start with radius r = initial_radius, centre
// c = p + r n; q = closest surface point to c; while |q - c| < r (1 - 1e-6) (the ball holds other surface
// points) shrink to the ball through p and q tangent at p: r = |p - q|^2 / (2 n.(p - q)). The final contact
// q counts as an opposite sheet only when its triangle normal is roughly opposite to the one at p
// (dot < opposite_dot, default -0.5): a ball squeezed by the neighbouring face at a convex sharp edge or by
// the sheet's own curvature is not a thin part (its radius is reported as +inf), so CAD edges and corners
// do not ask for refinement.
#pragma once
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "../core/parallel.hpp"
#include "../core/types.hpp"

HEXGEN_NAMESPACE_BEGIN

struct LocalThicknessOptions {
    /// Starting ball radius (world units); balls larger than this are not needed (a part that thick is not
    /// thin). <= 0: 0.25 x the surface's bounding-box diagonal. Default 0.
    double initial_radius = 0.0;
    /// The contact's triangle normal . n(p) must be below this for an opposite sheet. Default -0.5.
    double opposite_dot = -0.5;
    /// Shrinking iterations per triangle. Default 30.
    int max_iterations = 30;
    /// Rings of neighbouring triangles (through shared vertices) that take a triangle's radius when smaller
    /// than their own: a thin part's rim and tip, where the ball is squeezed sideways, are marked too. Default 1.
    int spread_rings = 1;
    /// Worker threads (<= 0: all hardware threads). Default 1.
    int threads = 1;
};

struct LocalThickness {
    std::vector<double> radius;  ///< per triangle: inner medial ball radius, +inf when not thin / unused
    double min_radius = std::numeric_limits<double>::infinity();
    Index thin_triangles = 0;    ///< triangles with a finite radius
};

/// Per-triangle inner medial radius (see the header comment).
template <class Surface>
LocalThickness local_thickness(const Surface& surface, const LocalThicknessOptions& opt = {}) {
    const auto& sm = surface.surface();
    const Index nt = sm.num_triangles();
    LocalThickness out;
    out.radius.assign(static_cast<std::size_t>(nt), std::numeric_limits<double>::infinity());
    const double r0 = opt.initial_radius > 0 ? opt.initial_radius : 0.25 * surface.diagonal();
    parallel_for(static_cast<std::size_t>(nt), opt.threads, [&](std::size_t ti) {
        const Index t = static_cast<Index>(ti);
        if (!surface.uses_triangle(t)) return;
        const Vec3 nout = surface.triangle_normal(t);
        if (!(nout.squaredNorm() > 0.5)) return;
        const auto& tr = sm.triangles[ti];
        const Point p = (sm.points[tr[0]] + sm.points[tr[1]] + sm.points[tr[2]]) / 3.0;
        const Vec3 n = -nout;  // inward
        double r = r0;
        Index contact = invalid_index;
        for (int it = 0; it < opt.max_iterations; ++it) {
            const Point c = p + r * n;
            const auto q = surface.closest_point(c);
            if (q.triangle == invalid_index || !(q.distance < r * (1 - 1e-6))) break;
            const Vec3 d = p - q.point;
            const double dn = n.dot(-d);  // n.(q - p)
            if (!(dn > 1e-14 * r)) break;  // q on the tangent plane or behind: keep r
            const double rn = d.squaredNorm() / (2 * dn);
            if (!(rn < r)) break;
            r = rn;
            contact = q.triangle;
            if (r < 1e-9 * r0) break;
        }
        if (contact == invalid_index) return;
        if (surface.triangle_normal(contact).dot(nout) < opt.opposite_dot) out.radius[ti] = r;
    });
    if (opt.spread_rings > 0) {
        std::vector<double> vr(sm.points.size());
        for (int ring = 0; ring < opt.spread_rings; ++ring) {
            std::fill(vr.begin(), vr.end(), std::numeric_limits<double>::infinity());
            for (Index t = 0; t < nt; ++t)
                for (Index v : sm.triangles[static_cast<std::size_t>(t)]) vr[v] = std::min(vr[v], out.radius[static_cast<std::size_t>(t)]);
            for (Index t = 0; t < nt; ++t) {
                if (!surface.uses_triangle(t)) continue;
                for (Index v : sm.triangles[static_cast<std::size_t>(t)])
                    out.radius[static_cast<std::size_t>(t)] = std::min(out.radius[static_cast<std::size_t>(t)], vr[v]);
            }
        }
    }
    for (double r : out.radius)
        if (std::isfinite(r)) {
            ++out.thin_triangles;
            out.min_radius = std::min(out.min_radius, r);
        }
    return out;
}

HEXGEN_NAMESPACE_END
