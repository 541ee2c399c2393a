#include <doctest/doctest.h>

#include <hexgen/boundary/core_misses.hpp>
#include <hexgen/tree/point_halo.hpp>

#include <random>

#include "analytic_surfaces.hpp"
#include "box_surface.hpp"
#include "test_support.hpp"

using namespace hexgen;
using namespace hexgen_test;

namespace {
/// Distance from p to the surface of the axis-aligned box [lo, hi] (p outside or inside).
double box_surface_distance(const Point& p, const Point& lo, const Point& hi) {
    const Eigen::Vector3d out = (lo - p).cwiseMax(p - hi).cwiseMax(0.0);
    if (out.squaredNorm() > 0) return out.norm();
    return std::min({p.x() - lo.x(), hi.x() - p.x(), p.y() - lo.y(), hi.y() - p.y(), p.z() - lo.z(), hi.z() - p.z()});
}
}  // namespace

TEST_CASE("core misses: the input samples farther than reach from the core boundary, farthest first") {
    // core: the cube [-0.5, 0.5]^3 of 0.1 hexes; input: the box [-0.6, 2.0] x [-0.6, 0.6]^2 around it, whose
    // long arm beyond x = 0.5 has no core (a part of the solid the clearance took away)
    HexMesh core = uniform_grid(Point(-0.5, -0.5, -0.5), 0.1, {10, 10, 10});
    compute_boundary(core);
    const Point lo(-0.5, -0.5, -0.5), hi(0.5, 0.5, 0.5);
    const SurfaceMesh input = box_surface(Point(-0.6, -0.6, -0.6), Point(2.0, 0.6, 0.6), 4);
    CoreMissOptions o;
    o.reach = 0.3;
    o.spacing = 0.05;
    o.threads = 2;
    const CoreMisses m = find_core_misses(core, input, o);
    REQUIRE(m.samples > 1000);
    REQUIRE(!m.points.empty());
    CHECK(m.far == m.points.size());
    CHECK(m.points.size() == m.distances.size());
    double prev = 1e300;
    for (std::size_t i = 0; i < m.points.size(); ++i) {
        const double d = box_surface_distance(m.points[i], lo, hi);
        CHECK(d == doctest::Approx(m.distances[i]).epsilon(1e-9));
        CHECK(m.distances[i] > o.reach);
        CHECK(m.distances[i] <= prev);
        prev = m.distances[i];
        CHECK(m.points[i].x() > 0.5);  // only the arm is missed: the sides near the core are within 0.1..0.17
    }
    CHECK(m.distances.front() == doctest::Approx(m.max_distance));
    CHECK(m.max_distance == doctest::Approx(std::sqrt(1.5 * 1.5 + 0.1 * 0.1 + 0.1 * 0.1)).epsilon(1e-6));  // corner (2, .6, .6)
    // the cap keeps the farthest
    o.max_points = 10;
    const CoreMisses c = find_core_misses(core, input, o);
    CHECK(c.points.size() == 10);
    CHECK(c.far == m.far);
    CHECK(c.distances.back() >= m.distances[9] - 1e-12);
    // no core boundary: no miss; bad options: an error
    CHECK(find_core_misses(HexMesh{}, input, {.reach = 0.3, .spacing = 0.05}).points.empty());
    CHECK_THROWS_AS(find_core_misses(core, input, {.reach = 0, .spacing = 0.05}), Error);
}

TEST_CASE("PointHalo: splits exactly the cells a ball around a point meets; thin_points covers the input") {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::vector<Point> pts;
    for (int i = 0; i < 300; ++i) pts.emplace_back(u(rng), u(rng), 0.3 * u(rng));
    const PointGrid grid(pts, 0.1);
    for (int i = 0; i < 2000; ++i) {
        const Point q(1.2 * u(rng), 1.2 * u(rng), u(rng));
        const double r = i % 2 ? 0.05 : 0.7;  // within one bucket, and the scan of all points
        bool brute = false;
        for (const Point& p : pts) brute = brute || (p - q).norm() <= r;
        CHECK(grid.any_within(q, r) == brute);
    }
    CellView c;
    c.level = 3;
    c.center = pts[5] + Point(0.19, 0, 0);
    c.diagonal = 0.2;
    PointHalo ph{&grid, 4, 0.1};
    CHECK(ph(c));  // 0.19 <= 0.1 + 0.1
    ph.level = 3;
    CHECK_FALSE(ph(c));  // at its level already
    const PointGrid none;
    CHECK_FALSE(PointHalo{&none, 10, 1.0}(c));
    // thin_points: every input point within cell * sqrt(3) of a kept one, kept ones a subset
    const std::vector<Point> t = thin_points(pts, 0.25);
    CHECK(t.size() < pts.size());
    for (const Point& p : pts) {
        double best = 1e300;
        for (const Point& k : t) best = std::min(best, (k - p).norm());
        CHECK(best <= 0.25 * std::sqrt(3.0) + 1e-12);
    }
}
