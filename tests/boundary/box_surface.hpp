// Test helper: the closed, outward triangle surface of an axis-aligned box [lo, hi], each face a k x k grid
// of quads split into two triangles (a thin slab when one extent is small).
#pragma once
#include <array>
#include <map>
#include <vector>

#include <hexgen/core/surface_mesh.hpp>

namespace hexgen_test {

inline hexgen::SurfaceMesh box_surface(hexgen::Point lo, hexgen::Point hi, int k) {
    using hexgen::Index;
    using hexgen::Point;
    hexgen::SurfaceMesh s;
    auto coord = [&](int axis, int i) { return i == 0 ? lo[axis] : i == k ? hi[axis] : lo[axis] + (hi[axis] - lo[axis]) * i / k; };
    // face: axis a, side (0: lo, 1: hi); the two other axes b, c in cyclic order so (b x c) = +e_a
    for (int a = 0; a < 3; ++a)
        for (int side = 0; side < 2; ++side) {
            const int b = (a + 1) % 3, c = (a + 2) % 3;
            const Index base = static_cast<Index>(s.points.size());
            for (int j = 0; j <= k; ++j)
                for (int i = 0; i <= k; ++i) {
                    Point p;
                    p[a] = side ? hi[a] : lo[a];
                    p[b] = coord(b, i);
                    p[c] = coord(c, j);
                    s.points.push_back(p);
                }
            auto id = [&](int i, int j) { return base + static_cast<Index>(j * (k + 1) + i); };
            for (int j = 0; j < k; ++j)
                for (int i = 0; i < k; ++i) {
                    const Index v0 = id(i, j), v1 = id(i + 1, j), v2 = id(i + 1, j + 1), v3 = id(i, j + 1);
                    if (side) {  // outward +e_a: counter-clockwise in (b, c)
                        s.triangles.push_back({v0, v1, v2});
                        s.triangles.push_back({v0, v2, v3});
                    } else {
                        s.triangles.push_back({v0, v2, v1});
                        s.triangles.push_back({v0, v3, v2});
                    }
                }
        }
    // weld the duplicated edge vertices (exact: they are computed from the same expressions)
    std::map<std::array<double, 3>, Index> ids;
    std::vector<Index> remap(s.points.size());
    hexgen::SurfaceMesh w;
    for (std::size_t v = 0; v < s.points.size(); ++v) {
        const std::array<double, 3> key{s.points[v].x(), s.points[v].y(), s.points[v].z()};
        auto [it, fresh] = ids.emplace(key, static_cast<Index>(w.points.size()));
        if (fresh) w.points.push_back(s.points[v]);
        remap[v] = it->second;
    }
    for (const auto& t : s.triangles) w.triangles.push_back({remap[t[0]], remap[t[1]], remap[t[2]]});
    return w;
}

}  // namespace hexgen_test
