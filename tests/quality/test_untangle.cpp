// Untangling: inverted hexes inside a grid and at the boundary are repaired; failure is reported loudly.
#include <hexgen/quality/improve.hpp>
#include <hexgen/quality/untangle.hpp>

#include <doctest/doctest.h>

#include <random>
#include <string>

#include "test_smooth_support.hpp"
#include "test_support.hpp"

using namespace hexgen;
using namespace hexgen_test;

namespace {
QualityStats stats(const HexMesh& m) { return detail::stats_of(m, 1); }
Index gid(int i, int j, int k, int n) { return i + (n + 1) * (j + (n + 1) * k); }
}  // namespace

TEST_CASE("untangle: an interior vertex pushed through its neighbour is pulled back") {
    HexMesh m = grid_mesh(4, 4, 4);
    m.points[gid(2, 2, 2, 4)] += Vec3(1.4, 0.2, -0.1);  // past the vertex at (3,2,2)
    REQUIRE(stats(m).inverted > 0);
    detail::NoSurface none;
    const UntangleReport r = untangle(m, none);
    CHECK(r.inverted_before > 0);
    CHECK(r.inverted_remaining == 0);
    CHECK(r.hexes_untangled == r.inverted_before);
    CHECK(r.vertices_moved > 0);
    CHECK(stats(m).inverted == 0);
}

TEST_CASE("untangle: a tangled cluster of several vertices") {
    HexMesh m = grid_mesh(6, 6, 6);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-0.9, 0.9);
    for (int k = 2; k <= 4; ++k)
        for (int j = 2; j <= 4; ++j)
            for (int i = 2; i <= 4; ++i) m.points[gid(i, j, k, 6)] += Vec3(u(rng), u(rng), u(rng));
    const Index inv0 = stats(m).inverted;
    REQUIRE(inv0 > 0);
    UntangleOptions o;
    o.threads = 2;
    const UntangleReport r = untangle(m, detail::NoSurface{}, o);
    CHECK(r.inverted_before == inv0);
    CHECK(r.inverted_remaining == 0);
    CHECK(stats(m).inverted == 0);
}

TEST_CASE("untangle: a folded boundary quad on a sphere is repaired on the surface") {
    const SphereSurface sphere;
    HexMesh m = build_buffer_mesh(sphere, 0.15, Point(-1.1, -1.1, -1.1), Point(1.1, 1.1, 1.1), 1);
    // slide one boundary vertex across its neighbour along the surface
    const Quad q = m.boundary[m.boundary.size() / 2].nodes;
    const Point a = m.points[q[0]], b = m.points[q[2]];
    m.points[q[0]] = sphere.closest_point(a + 1.6 * (b - a)).point;
    REQUIRE(stats(m).inverted > 0);
    const UntangleReport r = untangle(m, sphere);
    CHECK(r.inverted_remaining == 0);
    CHECK(stats(m).inverted == 0);
    // still on the sphere (phase 1 sufficed) or reported off it
    Index off = 0;
    for (const auto& bq : m.boundary)
        for (Index v : bq.nodes) off += std::abs(sphere.signed_distance(m.points[v])) > 1e-9;
    CHECK(off <= r.off_surface_vertices * 8);  // a vertex is counted once per quad here
}

TEST_CASE("untangle reports failure loudly when the tangled vertices are locked") {
    HexMesh m = grid_mesh(3, 3, 3);
    const Index v = gid(1, 1, 1, 3);
    m.points[v] += Vec3(1.5, 1.5, 1.5);
    REQUIRE(stats(m).inverted > 0);
    UntangleOptions o;
    o.locked.assign(m.points.size(), 1);
    const UntangleReport r = untangle(m, detail::NoSurface{}, o);
    CHECK(r.inverted_remaining > 0);
    CHECK(r.inverted_remaining == r.inverted_before);
    ImproveOptions io;
    io.locked.assign(m.points.size(), 1);
    const ImproveReport ir = improve_quality(m, detail::NoSurface{}, io);
    CHECK(ir.status == ImproveStatus::inverted_remaining);
    CHECK(ir.inverted_remaining > 0);
    CHECK(std::string(to_string(ir.status)) == "inverted_remaining");
}

TEST_CASE("untangle leaves a valid mesh untouched") {
    HexMesh m = grid_mesh(3, 2, 2);
    const auto before = m.points;
    const UntangleReport r = untangle(m, detail::NoSurface{});
    CHECK(r.inverted_before == 0);
    CHECK(r.passes == 0);
    CHECK(m.points == before);
}

TEST_CASE("reproject_boundary puts displaced boundary vertices back on the surface") {
    const SphereSurface sphere;
    HexMesh m = build_buffer_mesh(sphere, 0.2, Point(-1.1, -1.1, -1.1), Point(1.1, 1.1, 1.1), 1);
    const Index v = m.boundary[0].nodes[0];
    m.points[v] *= 1.01;
    CHECK(reproject_boundary(m, sphere, 1, {}, 0.0) == 0);
    CHECK(std::abs(sphere.signed_distance(m.points[v])) < 1e-12);
}
