// The boundary max-min of the interior smoothing stage (pipeline/stages/interior_smooth_stage.hpp): boundary
// vertices slide along the surface; the step is kept only when the minimum rises and the Hausdorff distance and
// the boundary contacts do not grow.
#include <hexgen/pipeline/stages/interior_smooth_stage.hpp>

#include <doctest/doctest.h>

#include <cmath>

#include "../boundary/box_surface.hpp"
#include "test_smooth_support.hpp"

using namespace hexgen;
using namespace hexgen_test;

namespace {
// a 4x4x4 grid of unit cubes filling the box [0, 4]^3, with one vertex of the top face slid along the face so
// that its hexes fall below 0.5 (the vertex stays on the surface)
HexMesh slid_grid(Index& moved) {
    HexMesh m = grid_mesh(4, 4, 4);
    detail::ensure_boundary(m);
    moved = invalid_index;
    for (Index v = 0; v < m.num_points(); ++v)
        if ((m.points[v] - Point(2, 2, 4)).norm() < 1e-12) moved = v;
    REQUIRE(moved != invalid_index);
    m.points[moved] = Point(2.45, 2.4, 4);  // its worst hex: 0.25
    return m;
}
}  // namespace

TEST_CASE("InteriorSmoothStage::apply_boundary: a slid boundary vertex is moved back along the surface, Hausdorff kept") {
    const SurfaceIndex index(box_surface(Point(0, 0, 0), Point(4, 4, 4), 4));
    Index v = invalid_index;
    HexMesh a = slid_grid(v);
    const QualityStats s0 = detail::stats_of(a, 1);
    REQUIRE(s0.inverted == 0);
    REQUIRE(s0.min < 0.5);
    const InteriorSmoothStage stage;
    CHECK(stage.boundary_max_min);
    const InteriorSmoothStage::BoundaryResult r = stage.apply_boundary(a, index, 1);
    CHECK(r.ran);
    CHECK(r.kept);
    CHECK(r.sweep.vertices_moved > 0);
    CHECK(r.min_after > r.min_before + 0.1);
    CHECK(r.attempts == 1);
    CHECK(detail::stats_of(a, 1).min == doctest::Approx(r.min_after));
    CHECK(std::abs(a.points[v].z() - 4.0) < 1e-9);  // still on the top face
    CHECK(r.hausdorff_after <= r.hausdorff_before + 1e-6);
    CHECK(r.contacts_after == 0);
    // every boundary vertex stays on the surface
    for (const auto& q : a.boundary)
        for (Index u : q.nodes) CHECK((index.closest_point(a.points[u]).point - a.points[u]).norm() < 1e-9);
    // same mesh on any thread count
    Index v2 = invalid_index;
    HexMesh b = slid_grid(v2);
    stage.apply_boundary(b, index, 2);
    CHECK(a.points == b.points);
}

TEST_CASE("InteriorSmoothStage::apply_boundary: undone when a guard fails; locked vertices stay") {
    const SurfaceIndex index(box_surface(Point(0, 0, 0), Point(4, 4, 4), 4));
    Index v = invalid_index;
    HexMesh a = slid_grid(v);
    // a vertex of the bottom face lifted off the surface: the Hausdorff distance is 0.2 before and after
    Index w = invalid_index;
    for (Index u = 0; u < a.num_points(); ++u)
        if ((a.points[u] - Point(1, 1, 0)).norm() < 1e-12) w = u;
    REQUIRE(w != invalid_index);
    a.points[w] = Point(1, 1, -0.2);
    const std::vector<Point> start = a.points;
    {
        HexMesh m = a;
        const InteriorSmoothStage stage;
        const InteriorSmoothStage::BoundaryResult r = stage.apply_boundary(m, index, 1);
        CHECK(r.kept);
        CHECK(r.hausdorff_before == doctest::Approx(0.2).epsilon(0.05));
        CHECK(r.hausdorff_after <= 1.01 * r.hausdorff_before);
        CHECK(m.points != start);
    }
    {
        HexMesh m = a;
        InteriorSmoothStage stage;
        stage.hausdorff_slack = -0.5;  // any result fails the Hausdorff guard
        const InteriorSmoothStage::BoundaryResult r = stage.apply_boundary(m, index, 1);
        CHECK(r.sweep.vertices_moved > 0);
        CHECK_FALSE(r.kept);
        CHECK(m.points == start);
    }
    {
        HexMesh m = a;
        InteriorSmoothStage stage;
        stage.max_min_gain = 10.0;  // the minimum cannot rise that much
        const InteriorSmoothStage::BoundaryResult r = stage.apply_boundary(m, index, 1);
        CHECK_FALSE(r.kept);
        CHECK(m.points == start);
    }
    {
        HexMesh m = a;
        const InteriorSmoothStage stage;
        std::vector<std::uint8_t> locked(m.points.size(), 1);
        const InteriorSmoothStage::BoundaryResult r = stage.apply_boundary(m, index, 1, locked);
        CHECK(r.sweep.vertices_moved == 0);
        CHECK_FALSE(r.kept);
        CHECK(m.points == start);
    }
}

TEST_CASE("InteriorSmoothStage::apply with the surface: the boundary step runs after the interior sweep, the minimum never below it") {
    const SurfaceIndex index(box_surface(Point(0, 0, 0), Point(4, 4, 4), 4));
    Index v = invalid_index;
    HexMesh a = slid_grid(v);
    HexMesh b = a;
    const InteriorSmoothStage stage;
    const InteriorSmoothStage::Result fixed = stage.apply(a, 1);  // boundary fixed
    const InteriorSmoothStage::Result slid = stage.apply(b, 1, {}, &index);
    CHECK_FALSE(fixed.boundary.ran);
    CHECK(slid.boundary.ran);
    CHECK(slid.boundary.kept);
    CHECK(detail::stats_of(b, 1).min > detail::stats_of(a, 1).min + 0.1);
    CHECK(a.points[v] == Point(2.45, 2.4, 4));  // without the surface the boundary stays
}
