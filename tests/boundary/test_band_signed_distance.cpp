#include <doctest/doctest.h>

#include <hexgen/boundary/buffer_zone.hpp>
#include <hexgen/boundary/detail/band_signed_distance.hpp>
#include <hexgen/geometry/surface_index.hpp>

#include <cmath>

#include "analytic_surfaces.hpp"
#include "box_surface.hpp"

using namespace hexgen;
using namespace hexgen_test;

namespace {
/// A SurfaceIndex seen through signed_distance / closest_point only (the generic path of the buffer zone).
struct PlainSurface {
    const SurfaceIndex* s;
    double signed_distance(const Point& p) const { return s->signed_distance(p); }
    ClosestPoint closest_point(const Point& p) const { return s->closest_point(p); }
};

SurfaceMesh two_boxes(bool open) {
    SurfaceMesh a = box_surface(Point(-0.93, -0.71, -0.62), Point(-0.07, 0.69, 0.58), 3);
    const SurfaceMesh b = box_surface(Point(0.13, -0.41, -0.33), Point(0.87, 0.47, 0.39), 2);
    const Index off = a.num_points();
    for (const Point& p : b.points) a.points.push_back(p);
    for (Tri t : b.triangles) {
        for (Index& v : t) v += off;
        a.triangles.push_back(t);
    }
    if (open) a.triangles.resize(a.triangles.size() - 4);  // two quads of the second box's last face: a hole
    return a;
}
}  // namespace

TEST_CASE("band signed distances: exact in the band, the winding sign beyond it, closed and open surfaces") {
    for (bool open : {false, true}) {
        CAPTURE(open);
        const SurfaceIndex idx(two_boxes(open), {.threads = 2});
        CHECK(detail::used_triangles_closed(idx) == !open);
        const HexMesh grid = grid_around(1.1, 0.9, 0.8, 0.05);
        const detail::VertexHexes vh = detail::vertex_hexes(grid);
        const std::size_t np = grid.points.size();
        std::vector<double> min_band(np, 0.04), dist(np), ref(np);
        detail::band_signed_distances(grid, idx, vh, std::span<const double>(min_band), std::span<double>(dist), 2);
        idx.signed_distances(std::span<const Point>(grid.points), std::span<double>(ref), 2);
        std::size_t beyond = 0, inside = 0;
        for (std::size_t v = 0; v < np; ++v) {
            CHECK((dist[v] < 0) == (ref[v] < 0));
            if (dist[v] != ref[v]) {
                ++beyond;
                CHECK(std::abs(dist[v]) <= std::abs(ref[v]) * (1 + 1e-12));
                CHECK(std::abs(dist[v]) >= 0.04);  // beyond: the band's value, never less than min_band
            }
            inside += ref[v] < 0;
        }
        CHECK(beyond > np / 4);  // most grid vertices are far from the boxes
        CHECK(inside > np / 10);
        // the same on one thread
        std::vector<double> d1(np);
        detail::band_signed_distances(grid, idx, vh, std::span<const double>(min_band), std::span<double>(d1), 1);
        CHECK(d1 == dist);
        // the buffer zone decides as with exact distances (the generic path computes them all)
        const BufferZoneResult z = clear_buffer_zone(grid, idx, {.threads = 2});
        const BufferZoneResult zr = clear_buffer_zone(grid, PlainSurface{&idx}, {.threads = 2});
        CHECK(z.hex_origin.size() > 100);
        CHECK(z.hex_origin == zr.hex_origin);
        CHECK(z.point_origin == zr.point_origin);
    }
}
