// hexgen/boundary/core_misses.hpp
// Where a core misses the input: points of the input surface with no core boundary within a few cells.
//
// After buffer-zone clearance the core boundary runs about half a cell to one and a half cells inside the
// surface. Where a part of the solid is thinner than that (a wall between a hole and the outside, a bar of a
// handle, the wall between two holes), no core cell survives and the part's surface is farther from the core
// boundary: there the core loses a handle or merges two holes, and its boundary's topology differs from the
// input's. find_core_misses samples the input surface (every triangle on a barycentric grid at most `spacing`
// apart, its corners included), measures each sample's distance to the core boundary (a SurfaceIndex of the
// core's boundary quads, two triangles each) and returns the samples farther than `reach` from it, farthest
// first. The topology retry of try_mesh (pipeline/mesh.hpp) refines the tree around them only.
//
// Input:  core: a HexMesh with its boundary quads (compute_boundary); surface: the input triangles;
//         options: reach and spacing (world lengths; the pipeline passes multiples of the finest edge).
// Output: CoreMisses { points (farthest first, at most max_points), distances (same order), samples,
//         max_distance (over all samples), far (samples beyond reach, before the max_points cap) }.
// Degenerate input (no boundary quad, no triangle) gives no miss.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numeric>
#include <vector>

#include "../core/hex_mesh.hpp"
#include "../core/parallel.hpp"
#include "../core/surface_mesh.hpp"
#include "../geometry/surface_index.hpp"

HEXGEN_NAMESPACE_BEGIN

struct CoreMissOptions {
    double reach = 0.0;            ///< a sample farther than this from the core boundary is a miss (world). Must be > 0.
    double spacing = 0.0;          ///< largest distance between the samples of a triangle (world). Must be > 0.
    int max_per_edge = 64;         ///< at most this many sample intervals along a triangle edge. Default 64.
    std::size_t max_points = 50'000;  ///< at most this many misses returned (the farthest). Default 5e4.
    int threads = 0;               ///< worker threads (<= 0: all). Default 0.
};

struct CoreMisses {
    std::vector<Point> points;      ///< input-surface samples farther than reach from the core boundary, farthest first
    std::vector<double> distances;  ///< their distances to the core boundary
    std::size_t samples = 0;        ///< samples measured
    std::size_t far = 0;            ///< samples beyond reach (before the max_points cap)
    double max_distance = 0.0;      ///< largest sample distance to the core boundary
};

inline CoreMisses find_core_misses(const HexMesh& core, const SurfaceMesh& surface, const CoreMissOptions& o) {
    if (!(o.reach > 0) || !(o.spacing > 0)) throw Error("find_core_misses: reach and spacing must be > 0");
    CoreMisses out;
    if (core.boundary.empty() || surface.triangles.empty()) return out;
    SurfaceMesh b;
    b.points = core.points;
    b.triangles.reserve(2 * core.boundary.size());
    for (const BoundaryQuad& q : core.boundary) {
        b.triangles.push_back({q.nodes[0], q.nodes[1], q.nodes[2]});
        b.triangles.push_back({q.nodes[0], q.nodes[2], q.nodes[3]});
    }
    const SurfaceIndex idx(b, SurfaceIndexOptions{.repair_orientation = false, .threads = o.threads});
    // samples: a barycentric grid of n intervals per edge on every triangle
    std::vector<Point> pts;
    const int cap = std::max(1, o.max_per_edge);
    for (const Tri& t : surface.triangles) {
        const Point& a = surface.points[t[0]];
        const Point& p1 = surface.points[t[1]];
        const Point& p2 = surface.points[t[2]];
        const double longest = std::max({(p1 - a).norm(), (p2 - p1).norm(), (a - p2).norm()});
        if (!std::isfinite(longest)) continue;
        const int n = std::clamp(static_cast<int>(std::ceil(longest / o.spacing)), 1, cap);
        for (int i = 0; i <= n; ++i)
            for (int j = 0; i + j <= n; ++j) {
                const double u = static_cast<double>(i) / n, v = static_cast<double>(j) / n;
                pts.push_back(a + u * (p1 - a) + v * (p2 - a));
            }
    }
    std::vector<ClosestPoint> cp(pts.size());
    idx.closest_points(pts, cp, o.threads);
    out.samples = pts.size();
    std::vector<std::size_t> far;
    for (std::size_t i = 0; i < pts.size(); ++i) {
        out.max_distance = std::max(out.max_distance, cp[i].distance);
        if (cp[i].distance > o.reach) far.push_back(i);
    }
    out.far = far.size();
    std::stable_sort(far.begin(), far.end(), [&](std::size_t x, std::size_t y) { return cp[x].distance > cp[y].distance; });
    if (far.size() > o.max_points) far.resize(o.max_points);
    out.points.reserve(far.size());
    out.distances.reserve(far.size());
    for (std::size_t i : far) {
        out.points.push_back(pts[i]);
        out.distances.push_back(cp[i].distance);
    }
    return out;
}

HEXGEN_NAMESPACE_END
