// hexgen/pipeline/builtin_surface.hpp
// Analytic closed surfaces, triangulated: the input hexgen-mesh uses when it is given no file, and handy
// test inputs.
//
//   SurfaceMesh builtin_surface(const BuiltinSurfaceOptions& = {})
//
// Shapes (all closed 2-manifolds, consistently oriented with outward normals, no self-intersection):
//   BuiltinShape::bumpy_torus  torus around z, major radius 1, minor radius 0.4 (1 + 0.25 sin 3u) with u
//                              the angle around z: genus 1, varying curvature (the default)
//   BuiltinShape::blob         sphere of radius 1 with a smooth radial bump field
//                              r = 1 + 0.2 sin(3x) sin(2y) sin(2z) + 0.15 cos(4z), genus 0
//   BuiltinShape::sphere       unit sphere (icosphere), genus 0
// resolution: the torus uses 4*resolution x resolution quads split in two (default 48 -> 9216 triangles);
// the sphere and blob use an icosphere subdivided until it has at least 4*resolution^2 triangles.
#pragma once
#include <cmath>
#include <unordered_map>

#include "../core/error.hpp"
#include "../core/surface_mesh.hpp"

HEXGEN_NAMESPACE_BEGIN

enum class BuiltinShape { bumpy_torus, blob, sphere };

struct BuiltinSurfaceOptions {
    BuiltinShape shape = BuiltinShape::bumpy_torus;  ///< which surface
    int resolution = 48;                             ///< tessellation density (>= 4)
};

namespace detail {
inline SurfaceMesh icosphere(int min_triangles) {
    SurfaceMesh s;
    const double t = (1.0 + std::sqrt(5.0)) / 2.0;
    s.points = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
    for (auto& p : s.points) p.normalize();
    s.triangles = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                   {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
                   {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
    while (static_cast<int>(s.triangles.size()) < min_triangles) {
        std::unordered_map<std::uint64_t, Index> mid;
        auto midpoint = [&](Index a, Index b) {
            const std::uint64_t k = (std::uint64_t(std::min(a, b)) << 32) | std::uint64_t(std::max(a, b));
            auto [it, fresh] = mid.try_emplace(k, s.num_points());
            if (fresh) s.points.push_back((s.points[a] + s.points[b]).normalized());
            return it->second;
        };
        std::vector<Tri> next;
        next.reserve(s.triangles.size() * 4);
        for (const Tri& f : s.triangles) {
            const Index ab = midpoint(f[0], f[1]), bc = midpoint(f[1], f[2]), ca = midpoint(f[2], f[0]);
            next.push_back({f[0], ab, ca});
            next.push_back({f[1], bc, ab});
            next.push_back({f[2], ca, bc});
            next.push_back({ab, bc, ca});
        }
        s.triangles = std::move(next);
    }
    return s;
}
}  // namespace detail

/// A triangulated analytic closed surface (see the header comment).
inline SurfaceMesh builtin_surface(const BuiltinSurfaceOptions& opt = {}) {
    if (opt.resolution < 4 || opt.resolution > 4096) throw Error("builtin surface: resolution must be in [4, 4096]");
    SurfaceMesh s;
    const double pi = 3.14159265358979323846;
    if (opt.shape == BuiltinShape::bumpy_torus) {
        const int nu = 4 * opt.resolution, nv = opt.resolution;
        for (int i = 0; i < nu; ++i) {
            const double u = 2 * pi * i / nu;
            const double r = 0.4 * (1 + 0.25 * std::sin(3 * u));
            for (int j = 0; j < nv; ++j) {
                const double v = 2 * pi * j / nv;
                const double rho = 1.0 + r * std::cos(v);
                s.points.emplace_back(rho * std::cos(u), rho * std::sin(u), r * std::sin(v));
            }
        }
        auto id = [&](int i, int j) { return static_cast<Index>((i % nu) * nv + (j % nv)); };
        for (int i = 0; i < nu; ++i)
            for (int j = 0; j < nv; ++j) {
                // d/du x d/dv points into the tube: the quad (a, b, c, d) is listed clockwise from outside
                const Index a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
                s.triangles.push_back({a, c, d});
                s.triangles.push_back({a, b, c});
            }
    } else {
        s = detail::icosphere(4 * opt.resolution * opt.resolution);
        if (opt.shape == BuiltinShape::blob)
            for (auto& p : s.points) {
                const double r = 1 + 0.2 * std::sin(3 * p.x()) * std::sin(2 * p.y()) * std::sin(2 * p.z()) + 0.15 * std::cos(4 * p.z());
                p *= r;
            }
    }
    s.source_polygon.resize(s.triangles.size());
    for (std::size_t i = 0; i < s.triangles.size(); ++i) s.source_polygon[i] = static_cast<Index>(i);
    return s;
}

HEXGEN_NAMESPACE_END
