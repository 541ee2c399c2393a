// Global shape smoothing of the interior vertices (quality/shape_smooth.hpp) and its use in the interior stage.
#include <hexgen/pipeline/stages/interior_smooth_stage.hpp>
#include <hexgen/quality/shape_smooth.hpp>

#include <doctest/doctest.h>

#include <random>

#include "test_smooth_support.hpp"
#include "test_support.hpp"

using namespace hexgen;
using namespace hexgen_test;

TEST_CASE("hex_shape_energy: 8 for a cube, its gradient zero; infinite when a corner inverts") {
    HexMesh m = grid_mesh(1, 1, 1);
    std::array<Vec3, 8> g;
    CHECK(detail::hex_shape_energy(m.corners(0), &g) == doctest::Approx(8.0));
    for (const Vec3& x : g) CHECK(x.norm() < 1e-12);
    // a rhombohedron of the RD tree: eta = 3 / (3 * 16^(1/3)) * ... > 1 at every corner
    std::array<Point, 8> P = m.corners(0);
    const Vec3 e0(-1, 1, 1), e1(1, -1, 1), e2(1, 1, -1);
    for (int i = 0; i < 8; ++i) {
        const Point& c = m.points[m.hexes[0][i]];  // unit cube corner -> lattice combination
        P[i] = c[0] * e0 + c[1] * e1 + c[2] * e2;
    }
    const double eta = 9.0 / (3.0 * std::cbrt(16.0));  // |A|^2 = 9, det = 4
    CHECK(detail::hex_shape_energy(P, nullptr) == doctest::Approx(8 * eta));
    std::swap(P[0], P[6]);
    CHECK(std::isinf(detail::hex_shape_energy(P, nullptr)));
}

TEST_CASE("shape_smooth: a perfect grid does not move") {
    HexMesh m = grid_mesh(3, 3, 3);
    const std::vector<Point> before = m.points;
    const ShapeSmoothReport r = shape_smooth(m);
    for (std::size_t v = 0; v < before.size(); ++v) CHECK((m.points[v] - before[v]).norm() < 1e-9);
    CHECK(r.energy_after == doctest::Approx(1.0));
}

TEST_CASE("shape_smooth: a shaken grid gets better shapes, the boundary stays, no hex inverts, any thread count") {
    HexMesh a = shaken_grid(6, 3, 0.2);
    const QualityStats q0 = detail::stats_of(a, 1);
    REQUIRE(q0.inverted == 0);
    const std::vector<Point> before = a.points;
    HexMesh b = a;
    ShapeSmoothOptions o;
    const ShapeSmoothReport r = shape_smooth(a, o);
    o.threads = 2;
    shape_smooth(b, o);
    CHECK(r.moved);
    CHECK(r.energy_after < r.energy_before);
    CHECK(r.energy_after < 1.0 + 1e-3);  // the grid's own positions are the minimum
    const QualityStats q1 = detail::stats_of(a, 1);
    CHECK(q1.inverted == 0);
    CHECK(q1.mean > q0.mean);
    CHECK(q1.min > q0.min);
    const detail::SmoothTopology t = detail::build_topology(a);
    for (Index v = 0; v < a.num_points(); ++v) {
        if (t.on_boundary[v]) CHECK(a.points[v] == before[v]);
        CHECK(a.points[v] == b.points[v]);
    }
}

TEST_CASE("shape_smooth: locked vertices stay") {
    HexMesh m = shaken_grid(6, 5, 0.2);
    std::vector<std::uint8_t> locked(m.points.size(), 0);
    const Index v0 = 3 * 49 + 3 * 7 + 3;  // an interior vertex of the 7x7x7 node grid
    locked[v0] = 1;
    const Point p = m.points[v0];
    shape_smooth(m, {}, locked);
    CHECK(m.points[v0] == p);
}

TEST_CASE("InteriorSmoothStage::apply_shaped never lowers the minimum") {
    for (unsigned seed : {1u, 2u}) {
        HexMesh m = shaken_grid(6, seed, 0.2);
        const QualityStats q0 = detail::stats_of(m, 1);
        REQUIRE(q0.inverted == 0);
        InteriorSmoothStage st;
        const InteriorSmoothStage::Result r = st.apply_shaped(m, 1);
        const QualityStats q1 = detail::stats_of(m, 1);
        CHECK(q1.inverted == 0);
        CHECK(q1.min >= q0.min);
        CHECK(r.shape.moved);
        if (r.shape_kept) CHECK(q1.mean > q0.mean);
    }
}
