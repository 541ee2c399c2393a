// Test helper for the feature tests: the axis-aligned box [0,a]x[0,b]x[0,c] as 12 outward triangles, each
// face's two triangles from one source polygon per triangle (the reader's bookkeeping).
#pragma once
#include <hexgen/core/surface_mesh.hpp>

namespace hexgen_test {

inline hexgen::SurfaceMesh box_triangles(double a = 1, double b = 2, double c = 3) {
    hexgen::SurfaceMesh s;
    for (int i = 0; i < 8; ++i) s.points.push_back(hexgen::Point((i & 1) * a, ((i >> 1) & 1) * b, ((i >> 2) & 1) * c));
    const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (auto& f : q) {
        s.triangles.push_back({f[0], f[1], f[2]});
        s.triangles.push_back({f[0], f[2], f[3]});
    }
    for (hexgen::Index t = 0; t < 12; ++t) s.source_polygon.push_back(t);
    return s;
}

}  // namespace hexgen_test
