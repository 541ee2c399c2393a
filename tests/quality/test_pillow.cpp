// Boundary pillowing: every boundary hex ends with one boundary face, the mesh stays conforming and valid.
#include <hexgen/core/error.hpp>
#include <hexgen/quality/boundary_pillow.hpp>
#include <hexgen/quality/improve.hpp>

#include <doctest/doctest.h>

#include <random>
#include <string>

#include "test_smooth_support.hpp"
#include "test_support.hpp"

using namespace hexgen;
using namespace hexgen_test;

TEST_CASE("pillow_boundary on a 3x3x3 block: corners had 3 boundary faces, none keeps 2") {
    HexMesh m = grid_mesh(3, 3, 3);
    m.cell_attributes["level"] = std::vector<std::int32_t>(27, 4);
    REQUIRE(count_multi_boundary_hexes(m) == 20);  // 8 corners + 12 edges
    const PillowReport r = pillow_boundary(m);
    CHECK(r.applied);
    CHECK(r.multi_face_before == 20);
    CHECK(r.multi_face_after == 0);
    CHECK(r.hexes_added == 54);
    CHECK(r.vertices_added == 56);
    CHECK(r.inverted_after == 0);
    CHECK(m.num_hexes() == 27 + 54);
    CHECK(m.num_points() == 64 + 56);
    CHECK(m.cell_attributes["level"].size() == 81);
    CHECK(m.cell_attributes["level"][80] == 4);
    CHECK(faces_conforming(m));
    // the stored boundary matches a recomputed one, and each boundary quad is S2 of its new hex
    HexMesh again = m;
    compute_boundary(again);
    CHECK(again.boundary.size() == m.boundary.size());
    for (const auto& q : m.boundary) {
        CHECK(q.hex >= 27);
        CHECK(q.face == 1);
        CHECK(m.face(q.hex, q.face) == q.nodes);
    }
    CHECK(count_multi_boundary_hexes(again) == 0);
    CHECK(detail::stats_of(m, 1).inverted == 0);
    // the outer surface did not move
    for (const auto& q : m.boundary)
        for (Index v : q.nodes)
            for (int k = 0; k < 3; ++k) CHECK(m.points[v][k] == doctest::Approx(std::round(m.points[v][k])));
}

TEST_CASE("improve_quality pillows when needed and the pillowed box becomes good") {
    const BoxSurface box{1.0};
    HexMesh m = grid_mesh(2, 2, 2, 1.0, Point(-1, -1, -1));  // every hex has 3 boundary faces
    ImproveOptions o;
    const ImproveReport r = improve_quality(m, box, o);
    CHECK(r.pillow.ran);
    CHECK(r.hexes_pillowed == 24);
    CHECK(count_multi_boundary_hexes(m) == 0);
    CHECK(r.inverted_remaining == 0);
    CHECK(r.after.min >= 0.5);
    CHECK(faces_conforming(m));
    // box corners stay
    for (const auto& q : m.boundary)
        for (Index v : q.nodes) CHECK(std::abs(box.signed_distance(m.points[v])) < 1e-12);
}

TEST_CASE("improve_quality skips pillowing when no hex has two boundary faces") {
    HexMesh m = build_buffer_mesh(SphereSurface{}, 0.25, Point(-1.1, -1.1, -1.1), Point(1.1, 1.1, 1.1), 1);
    REQUIRE(count_multi_boundary_hexes(m) == 0);
    const Index n = m.num_hexes();
    const ImproveReport r = improve_quality(m, SphereSurface{}, ImproveOptions{});
    CHECK(!r.pillow.ran);
    CHECK(m.num_hexes() == n);
    ImproveOptions always;
    always.pillow = PillowMode::always;
    const ImproveReport r2 = improve_quality(m, SphereSurface{}, always);
    CHECK(r2.pillow.ran);
    CHECK(m.num_hexes() == n + r2.hexes_pillowed);
    CHECK(r2.inverted_remaining == 0);
}

TEST_CASE("pillow_boundary rejects a non-manifold boundary") {
    // two cubes sharing one edge only
    HexMesh m = grid_mesh(2, 2, 1);
    m.hexes = {m.hexes[0], m.hexes[3]};
    compute_boundary(m);
    CHECK_THROWS_AS(pillow_boundary(m), Error);
}
