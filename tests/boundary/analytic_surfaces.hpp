// Test helpers for the boundary stages: analytic surfaces with the SurfaceIndex query interface
// (signed_distance, closest_point(p).point) and a uniform, conforming hex grid.
#pragma once
#include <hexgen/core/hex_mesh.hpp>

#include <cmath>

namespace hexgen_test {
using hexgen::Index;
using hexgen::Point;

struct Closest {
    Point point;
};

struct Sphere {
    Point c{0, 0, 0};
    double r = 1;
    double signed_distance(const Point& p) const { return (p - c).norm() - r; }
    Closest closest_point(const Point& p) const {
        hexgen::Vec3 d = p - c;
        double l = d.norm();
        return {l > 0 ? Point(c + r * d / l) : Point(c + Point(r, 0, 0))};
    }
};

/// Torus around the z axis: major radius R, minor radius r (genus 1).
struct Torus {
    double R = 1, r = 0.4;
    double signed_distance(const Point& p) const {
        double q = std::hypot(p.x(), p.y()) - R;
        return std::hypot(q, p.z()) - r;
    }
    Closest closest_point(const Point& p) const {
        double rho = std::hypot(p.x(), p.y());
        Point ring = rho > 0 ? Point(R * p.x() / rho, R * p.y() / rho, 0) : Point(R, 0, 0);
        hexgen::Vec3 d = p - ring;
        double l = d.norm();
        return {l > 0 ? Point(ring + r * d / l) : Point(ring + Point(0, 0, r))};
    }
};

/// Union of two disjoint spheres (two components).
struct TwoSpheres {
    Sphere a{{-1.2, 0, 0}, 0.8}, b{{1.2, 0, 0}, 0.8};
    double signed_distance(const Point& p) const { return std::min(a.signed_distance(p), b.signed_distance(p)); }
    Closest closest_point(const Point& p) const {
        return a.signed_distance(p) < b.signed_distance(p) ? a.closest_point(p) : b.closest_point(p);
    }
};

/// Uniform grid of n[0] x n[1] x n[2] unit-h cubes starting at lo (conforming, positive hexes).
inline hexgen::HexMesh uniform_grid(Point lo, double h, std::array<int, 3> n) {
    hexgen::HexMesh m;
    auto id = [&](int i, int j, int k) { return static_cast<Index>(i + (n[0] + 1) * (j + (n[1] + 1) * k)); };
    for (int k = 0; k <= n[2]; ++k)
        for (int j = 0; j <= n[1]; ++j)
            for (int i = 0; i <= n[0]; ++i) m.points.push_back(lo + h * Point(i, j, k));
    for (int k = 0; k < n[2]; ++k)
        for (int j = 0; j < n[1]; ++j)
            for (int i = 0; i < n[0]; ++i)
                m.hexes.push_back({id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k), id(i, j, k + 1),
                                   id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)});
    return m;
}

/// Grid covering the box [-ext, ext]^3 with cubes of edge h.
inline hexgen::HexMesh grid_around(double ext_x, double ext_y, double ext_z, double h) {
    std::array<int, 3> n{int(std::ceil(2 * ext_x / h)), int(std::ceil(2 * ext_y / h)), int(std::ceil(2 * ext_z / h))};
    return uniform_grid(Point(-n[0] * h / 2, -n[1] * h / 2, -n[2] * h / 2), h, n);
}

inline double hex_volume(const std::array<Point, 8>& P) {
    // 6 tets around the 0-6 diagonal
    static const int t[6][4] = {{0, 1, 2, 6}, {0, 2, 3, 6}, {0, 3, 7, 6}, {0, 7, 4, 6}, {0, 4, 5, 6}, {0, 5, 1, 6}};
    double v = 0;
    for (auto& q : t) v += (P[q[1]] - P[q[0]]).dot((P[q[2]] - P[q[0]]).cross(P[q[3]] - P[q[0]])) / 6.0;
    return v;
}

}  // namespace hexgen_test
