// Mean ascent of the middling hexes (quality/mean_ascent.hpp) and its step in improve_quality.
#include <hexgen/quality/improve.hpp>
#include <hexgen/quality/mean_ascent.hpp>
#include <hexgen/pipeline/stages/interior_smooth_stage.hpp>

#include <doctest/doctest.h>

#include <random>

#include "test_smooth_support.hpp"
#include "test_support.hpp"

using namespace hexgen;
using namespace hexgen_test;

namespace {
QualityStats stats(const HexMesh& m) { return detail::stats_of(m, 1); }

std::vector<double> hex_quality(const HexMesh& m) {
    std::vector<double> q;
    detail::all_hex_quality(m, q, 1);
    return q;
}
}  // namespace

TEST_CASE("raise_mean: a perfect grid does not move") {
    HexMesh m = grid_mesh(3, 3, 3);
    const std::vector<Point> before = m.points;
    detail::NoSurface none;
    const MeanAscentReport r = raise_mean(m, none);
    CHECK(r.initial_worklist == 0);
    CHECK(r.vertices_moved == 0);
    CHECK(m.points == before);
}

TEST_CASE("raise_mean raises the mean of a shaken grid, keeps its minimum and the floor, never inverts") {
    HexMesh m = shaken_grid(6, 5, 0.25);
    const std::vector<double> q0 = hex_quality(m);
    const QualityStats s0 = stats(m);
    REQUIRE(s0.inverted == 0);
    REQUIRE(s0.mean < 0.9);
    detail::NoSurface none;
    MeanAscentOptions o;
    o.threads = 1;
    o.threshold = 0.95;
    o.floor = 0.6;
    const MeanAscentReport r = raise_mean(m, none, o);
    const QualityStats s1 = stats(m);
    const std::vector<double> q1 = hex_quality(m);
    CHECK(r.vertices_moved > 0);
    CHECK(r.passes > 0);
    CHECK(r.floor == doctest::Approx(std::max(0.6, s0.min)));
    CHECK(s1.mean > s0.mean + 0.01);
    CHECK(s1.min >= s0.min);
    CHECK(s1.inverted == 0);
    // no hex ends below min(its start value, the floor)
    for (std::size_t h = 0; h < q0.size(); ++h) CHECK(q1[h] >= std::min(q0[h], r.floor) - 1e-12);
    // the boundary (no surface given) stays fixed
    const HexMesh g = grid_mesh(6, 6, 6);
    const detail::SmoothTopology t = detail::build_topology(m);
    for (Index v = 0; v < m.num_points(); ++v)
        if (t.on_boundary[v]) CHECK(m.points[v] == g.points[v]);
}

TEST_CASE("raise_mean: locked vertices stay, results do not depend on the thread count") {
    HexMesh a = shaken_grid(6, 11, 0.25), b = a;
    std::vector<std::uint8_t> locked(a.points.size(), 0);
    for (std::size_t i = 0; i < locked.size(); i += 4) locked[i] = 1;
    const std::vector<Point> before = a.points;
    detail::NoSurface none;
    MeanAscentOptions o;
    o.locked = locked;
    o.threshold = 0.95;
    o.threads = 1;
    raise_mean(a, none, o);
    o.threads = 2;
    raise_mean(b, none, o);
    CHECK(a.points == b.points);
    CHECK(a.points != before);
    for (std::size_t i = 0; i < locked.size(); ++i)
        if (locked[i]) CHECK(a.points[i] == before[i]);
}

TEST_CASE("improve_quality: the mean step raises the mean on a sphere, keeps the minimum and the surface") {
    const SphereSurface sphere;
    const HexMesh input = build_buffer_mesh(sphere, 0.12, Point(-1.1, -1.1, -1.1), Point(1.1, 1.1, 1.1), 1);
    ImproveOptions o;
    o.threads = 2;
    o.max_seconds = 0;
    o.run_max_min = true;
    o.polish_iterations = 0;
    HexMesh without = input;
    const ImproveReport r0 = improve_quality(without, sphere, o);
    o.run_mean = true;
    HexMesh with = input;
    const ImproveReport r1 = improve_quality(with, sphere, o);
    CHECK_FALSE(r0.mean.ran);
    CHECK(r1.mean.ran);
    CHECK(r1.mean.quality.min >= r1.max_min.quality.min);
    CHECK(r1.mean.quality.mean > r1.max_min.quality.mean);
    CHECK(r1.after.mean > r0.after.mean);
    CHECK(r1.after.min >= r0.after.min - 1e-12);
    CHECK(r1.inverted_remaining == 0);
    double worst = 0.0;
    for (const auto& q : with.boundary)
        for (Index v : q.nodes) worst = std::max(worst, std::abs(sphere.signed_distance(with.points[v])));
    CHECK(worst <= 1e-9);  // boundary vertices moved in the tangent plane and re-projected
}

TEST_CASE("raise_mean: vertices near hexes below keep_clear_below stay") {
    HexMesh m = shaken_grid(6, 5, 0.25);
    const std::vector<double> q = hex_quality(m);
    const double worst = *std::min_element(q.begin(), q.end());
    detail::NoSurface none;
    MeanAscentOptions o;
    o.threads = 1;
    o.threshold = 0.95;
    o.keep_clear_below = worst + 1e-9;  // the worst hex only: its vertices and their neighbours stay
    const std::vector<Point> before = m.points;
    detail::ensure_boundary(m);
    const detail::SmoothTopology t = detail::build_topology(m);
    std::vector<Index> held;
    for (Index h = 0; h < m.num_hexes(); ++h)
        if (q[h] < o.keep_clear_below) held.push_back(h);
    REQUIRE(held.size() == 1);
    std::vector<std::uint8_t> mark;
    const std::vector<Index> ring = detail::dilate(m, t, detail::vertices_of_hexes(m, held, mark));
    const MeanAscentReport r = raise_mean(m, none, o);
    CHECK(r.vertices_moved > 0);
    for (Index v : ring) CHECK(m.points[v] == before[v]);
    o.keep_clear_below = 1.1;  // every vertex held
    HexMesh m2 = shaken_grid(6, 5, 0.25);
    const std::vector<Point> before2 = m2.points;
    CHECK(raise_mean(m2, none, o).vertices_moved == 0);
    CHECK(m2.points == before2);
}

TEST_CASE("raise_mean: hold_boundary_hexes keeps every vertex of a hex with a boundary vertex") {
    HexMesh m = shaken_grid(6, 5, 0.25);
    const std::vector<Point> before = m.points;
    detail::NoSurface none;
    MeanAscentOptions o;
    o.threads = 1;
    o.threshold = 0.95;
    o.hold_boundary_hexes = true;
    const MeanAscentReport r = raise_mean(m, none, o);
    CHECK(r.vertices_moved > 0);  // the 6x6x6 grid has interior vertices two rings from the boundary
    detail::ensure_boundary(m);
    const detail::SmoothTopology t = detail::build_topology(m);
    for (Index h = 0; h < m.num_hexes(); ++h) {
        bool touches = false;
        for (Index v : m.hexes[h]) touches |= t.on_boundary[v] != 0;
        if (touches)
            for (Index v : m.hexes[h]) CHECK(m.points[v] == before[v]);
    }
}

TEST_CASE("InteriorSmoothStage: moves interior vertices next to the boundary too, never a boundary vertex; minimum and floor kept") {
    HexMesh a = shaken_grid(6, 7, 0.25);
    detail::ensure_boundary(a);
    HexMesh b = a;
    const std::vector<Point> before = a.points;
    const QualityStats s0 = stats(a);
    REQUIRE(s0.inverted == 0);
    const InteriorSmoothStage stage;
    CHECK_FALSE(stage.mean.move_boundary);
    CHECK_FALSE(stage.max_min.move_boundary);
    CHECK_FALSE(stage.mean.hold_boundary_hexes);
    const InteriorSmoothStage::Result res = stage.apply(a, 1);
    const MeanAscentReport& r = res.mean;
    stage.apply(b, 2);
    CHECK(a.points == b.points);  // same mesh on any thread count
    const QualityStats s1 = stats(a);
    CHECK(r.vertices_moved > 0);
    CHECK(res.max_min.vertices_moved > 0);
    CHECK(res.max_min_kept);
    CHECK(s1.mean > s0.mean + 0.005);
    CHECK(s1.min >= s0.min);
    const detail::SmoothTopology t = detail::build_topology(a);
    Index moved_next_to_boundary = 0;
    for (Index v = 0; v < a.num_points(); ++v) {
        if (t.on_boundary[v]) {
            CHECK(a.points[v] == before[v]);
            continue;
        }
        bool touches = false;  // a vertex of a hex with a boundary vertex: held by the smoothing's own mean step
        for (Index k = t.v2h_offset[v]; k < t.v2h_offset[v + 1]; ++k)
            for (Index u : a.hexes[t.v2h[k]]) touches |= t.on_boundary[u] != 0;
        if (touches && a.points[v] != before[v]) ++moved_next_to_boundary;
    }
    CHECK(moved_next_to_boundary > 0);
    // locked vertices stay
    HexMesh c = shaken_grid(6, 7, 0.25);
    std::vector<std::uint8_t> locked(c.points.size(), 1);
    const std::vector<Point> cb = c.points;
    const InteriorSmoothStage::Result rc = stage.apply(c, 1, locked);
    CHECK(rc.max_min.vertices_moved == 0);
    CHECK_FALSE(rc.max_min_kept);
    CHECK(rc.mean.vertices_moved == 0);
    CHECK(c.points == cb);
}
