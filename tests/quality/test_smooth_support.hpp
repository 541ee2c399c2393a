// Synthetic inputs for the quality-improvement tests and benchmark (no doctest here):
//   analytic surface projectors (sphere, ellipsoid, torus, box) with closest_point(p) -> {point, triangle,
//   distance} and signed_distance(p), and build_buffer_mesh(): a uniform grid core inside the surface after
//   buffer-zone clearance, its boundary vertices projected onto the surface, and one or two buffer layers of
//   hexes between the core boundary and the projected quads (the pipeline's hand-over to the quality stage).
#pragma once
#include <hexgen/core/hex_mesh.hpp>
#include <hexgen/quality/detail/smooth_common.hpp>
#include <hexgen/quality/scaled_jacobian.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <unordered_map>
#include <vector>

namespace hexgen_test {
using hexgen::Hex;
using hexgen::HexMesh;
using hexgen::Index;
using hexgen::Point;
using hexgen::Vec3;

struct SurfaceHit {
    Point point;
    Index triangle = -1;
    double distance = 0.0;
};

struct SphereSurface {
    Point center = Point::Zero();
    double radius = 1.0;
    SurfaceHit closest_point(const Point& p) const {
        Vec3 d = p - center;
        double l = d.norm();
        if (l < 1e-300) d = Vec3::UnitZ(), l = 1.0;
        const Point q = center + radius * d / l;
        return {q, -1, (q - p).norm()};
    }
    double signed_distance(const Point& p) const { return (p - center).norm() - radius; }
};

struct EllipsoidSurface {
    Vec3 axes{1.0, 0.7, 0.5};
    SurfaceHit closest_point(const Point& p) const {
        const Vec3 a2 = axes.cwiseProduct(axes);
        auto f = [&](double t) {
            double s = 0;
            for (int i = 0; i < 3; ++i) {
                const double v = axes[i] * p[i] / (t + a2[i]);
                s += v * v;
            }
            return s - 1.0;
        };
        // f decreases on (-min a^2, inf): bisection
        double lo = -a2.minCoeff() * (1 - 1e-12), hi = std::max(1.0, p.norm() * axes.maxCoeff());
        while (f(hi) > 0) hi *= 2;
        for (int it = 0; it < 100; ++it) {
            const double mid = 0.5 * (lo + hi);
            (f(mid) > 0 ? lo : hi) = mid;
        }
        const double t = 0.5 * (lo + hi);
        Point q;
        for (int i = 0; i < 3; ++i) q[i] = a2[i] * p[i] / (t + a2[i]);
        return {q, -1, (q - p).norm()};
    }
    double signed_distance(const Point& p) const {
        const double d = closest_point(p).distance;
        const double g = (p.cwiseQuotient(axes)).squaredNorm();
        return g < 1 ? -d : d;
    }
};

struct TorusSurface {  // around the z axis
    double R = 1.0, r = 0.45;
    Point ring(const Point& p) const {
        Vec3 d(p.x(), p.y(), 0);
        double l = d.norm();
        if (l < 1e-300) d = Vec3::UnitX(), l = 1;
        return R * d / l;
    }
    SurfaceHit closest_point(const Point& p) const {
        const Point c = ring(p);
        Vec3 d = p - c;
        double l = d.norm();
        if (l < 1e-300) d = Vec3::UnitZ(), l = 1;
        const Point q = c + r * d / l;
        return {q, -1, (q - p).norm()};
    }
    double signed_distance(const Point& p) const { return (p - ring(p)).norm() - r; }
};

struct BoxSurface {  // [-s, s]^3
    double s = 1.0;
    SurfaceHit closest_point(const Point& p) const {
        Point q = p;
        const bool inside = (p.array().abs() <= s).all();
        if (inside) {
            int k = 0;
            for (int i = 1; i < 3; ++i)
                if (std::abs(p[i]) > std::abs(p[k])) k = i;
            q[k] = p[k] >= 0 ? s : -s;
        } else {
            for (int i = 0; i < 3; ++i) q[i] = std::clamp(p[i], -s, s);
        }
        return {q, -1, (q - p).norm()};
    }
    double signed_distance(const Point& p) const {
        const double d = closest_point(p).distance;
        return (p.array().abs() <= s).all() ? -d : d;
    }
};

/// Grid of n[0] x n[1] x n[2] unit cubes scaled by h from lo (all cubes kept).
inline HexMesh grid_mesh(int nx, int ny, int nz, double h = 1.0, Point lo = Point::Zero()) {
    HexMesh m;
    auto id = [&](int i, int j, int k) { return static_cast<Index>(i + (nx + 1) * (j + (ny + 1) * k)); };
    for (int k = 0; k <= nz; ++k)
        for (int j = 0; j <= ny; ++j)
            for (int i = 0; i <= nx; ++i) m.points.push_back(lo + h * Point(i, j, k));
    for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i)
                m.hexes.push_back({id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k), id(i, j, k + 1),
                                   id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)});
    hexgen::compute_boundary(m);
    return m;
}

/// An n x n x n grid of unit cubes whose interior vertices are moved by up to `amount` per coordinate (seeded;
/// no hex inverted for amount <= 0.3): the starting mesh of the smoothing tests.
inline HexMesh shaken_grid(int n, unsigned seed, double amount) {
    HexMesh m = grid_mesh(n, n, n);
    hexgen::detail::ensure_boundary(m);
    const hexgen::detail::SmoothTopology t = hexgen::detail::build_topology(m);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-amount, amount);
    for (Index v = 0; v < m.num_points(); ++v)
        if (!t.on_boundary[v]) m.points[v] += Vec3(u(rng), u(rng), u(rng));
    return m;
}

/// True when the boundary link of vertex v (its boundary quads) is one cycle.
inline bool boundary_vertex_manifold(const HexMesh& m, const std::vector<std::vector<Index>>& v2q, Index v) {
    const auto& qs = v2q[v];
    if (qs.empty()) return true;
    std::vector<std::array<Index, 2>> link;
    for (Index q : qs) {
        const auto& nd = m.boundary[q].nodes;
        for (int i = 0; i < 4; ++i)
            if (nd[i] == v) link.push_back({nd[(i + 1) % 4], nd[(i + 3) % 4]});
    }
    std::size_t steps = 0;
    Index cur = link[0][0];
    do {
        int hits = 0;
        std::size_t f = 0;
        for (std::size_t j = 0; j < link.size(); ++j)
            if (link[j][1] == cur) ++hits, f = j;
        if (hits != 1) return false;
        cur = link[f][0];
        ++steps;
    } while (cur != link[0][0] && steps <= link.size());
    return steps == link.size();
}

/// Core + buffer mesh of a closed analytic surface: grid cubes of size h over [lo, hi] whose 8 corners are
/// deeper than clearance*h inside, made boundary-manifold, then boundary vertices projected and `layers`
/// (1 or 2) buffer layers inserted. Unused points are dropped; mesh.boundary is filled.
template <class Surface>
HexMesh build_buffer_mesh(const Surface& s, double h, Point lo, Point hi, int layers = 1, double clearance = 0.5) {
    const int nx = static_cast<int>(std::ceil((hi.x() - lo.x()) / h)), ny = static_cast<int>(std::ceil((hi.y() - lo.y()) / h)),
              nz = static_cast<int>(std::ceil((hi.z() - lo.z()) / h));
    HexMesh g = grid_mesh(nx, ny, nz, h, lo);
    std::vector<double> sd(g.points.size());
    for (std::size_t i = 0; i < sd.size(); ++i) sd[i] = s.signed_distance(g.points[i]);
    std::vector<std::uint8_t> keep(g.hexes.size(), 0);
    for (std::size_t c = 0; c < g.hexes.size(); ++c) {
        bool ok = true;
        for (Index v : g.hexes[c]) ok &= sd[v] < -clearance * h;
        keep[c] = ok;
    }
    HexMesh m;
    for (int round = 0; round < 100; ++round) {
        m = HexMesh{};
        m.points = g.points;
        for (std::size_t c = 0; c < g.hexes.size(); ++c)
            if (keep[c]) m.hexes.push_back(g.hexes[c]);
        hexgen::compute_boundary(m);
        std::vector<std::vector<Index>> v2q(m.points.size());
        for (Index q = 0; q < static_cast<Index>(m.boundary.size()); ++q)
            for (Index v : m.boundary[q].nodes) v2q[v].push_back(q);
        std::vector<std::uint8_t> badv(m.points.size(), 0);
        bool any = false;
        for (Index v = 0; v < m.num_points(); ++v)
            if (!boundary_vertex_manifold(m, v2q, v)) badv[v] = 1, any = true;
        if (!any) break;
        // drop, for every bad vertex, its kept cube closest to the surface
        std::vector<Index> best(m.points.size(), -1);
        for (std::size_t c = 0; c < g.hexes.size(); ++c)
            if (keep[c])
                for (Index v : g.hexes[c])
                    if (badv[v]) {
                        auto score = [&](std::size_t cc) { double x = -1e300; for (Index u : g.hexes[cc]) x = std::max(x, sd[u]); return x; };
                        if (best[v] < 0 || score(c) > score(best[v])) best[v] = static_cast<Index>(c);
                    }
        for (Index v = 0; v < m.num_points(); ++v)
            if (best[v] >= 0) keep[best[v]] = 0;
    }
    // buffer layer(s)
    const std::vector<hexgen::BoundaryQuad> core = m.boundary;
    std::vector<Index> proj(m.points.size(), -1), mid(m.points.size(), -1);
    for (const auto& q : core)
        for (Index v : q.nodes)
            if (proj[v] < 0) {
                const Point p = s.closest_point(m.points[v]).point;
                if (layers >= 2) {
                    mid[v] = m.num_points();
                    m.points.push_back(0.5 * (m.points[v] + p));
                }
                proj[v] = m.num_points();
                m.points.push_back(p);
            }
    for (const auto& q : core) {
        const auto& a = q.nodes;
        if (layers >= 2) {
            m.hexes.push_back({a[0], a[1], a[2], a[3], mid[a[0]], mid[a[1]], mid[a[2]], mid[a[3]]});
            m.hexes.push_back({mid[a[0]], mid[a[1]], mid[a[2]], mid[a[3]], proj[a[0]], proj[a[1]], proj[a[2]], proj[a[3]]});
        } else {
            m.hexes.push_back({a[0], a[1], a[2], a[3], proj[a[0]], proj[a[1]], proj[a[2]], proj[a[3]]});
        }
    }
    // compact
    std::vector<Index> remap(m.points.size(), -1);
    HexMesh out;
    for (auto& hx : m.hexes)
        for (Index& v : hx) {
            if (remap[v] < 0) {
                remap[v] = out.num_points();
                out.points.push_back(m.points[v]);
            }
            v = remap[v];
        }
    out.hexes = m.hexes;
    hexgen::compute_boundary(out);
    return out;
}

/// Max distance from the boundary quads (3x3 bilinear samples each) to the surface: a one-sided Hausdorff.
template <class Surface>
double boundary_deviation(const HexMesh& m, const Surface& s) {
    double d = 0;
    for (const auto& q : m.boundary) {
        const auto& n = q.nodes;
        for (int i = 0; i <= 2; ++i)
            for (int j = 0; j <= 2; ++j) {
                const double u = i / 2.0, v = j / 2.0;
                const Point p = (1 - u) * (1 - v) * m.points[n[0]] + u * (1 - v) * m.points[n[1]] + u * v * m.points[n[2]] +
                                (1 - u) * v * m.points[n[3]];
                d = std::max(d, std::abs(s.signed_distance(p)));
            }
    }
    return d;
}

/// Every face is shared by exactly two hexes or is a boundary quad (one hex); no face by three or more.
inline bool faces_conforming(const HexMesh& m) {
    std::vector<std::array<Index, 5>> keys;
    keys.reserve(m.hexes.size() * 6);
    for (Index h = 0; h < m.num_hexes(); ++h)
        for (int f = 0; f < 6; ++f) {
            auto q = m.face(h, f);
            std::sort(q.begin(), q.end());
            keys.push_back({q[0], q[1], q[2], q[3], h});
        }
    std::sort(keys.begin(), keys.end());
    for (std::size_t i = 0; i < keys.size();) {
        std::size_t j = i;
        while (j < keys.size() && std::equal(keys[i].begin(), keys[i].begin() + 4, keys[j].begin())) ++j;
        if (j - i > 2) return false;
        i = j;
    }
    return true;
}

}  // namespace hexgen_test
