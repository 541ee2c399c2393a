#include <doctest/doctest.h>

#include <hexgen/boundary/local_thickness.hpp>
#include <hexgen/boundary/surface_topology.hpp>
#include <hexgen/geometry/surface_index.hpp>

#include <cmath>

#include "box_surface.hpp"
#include "test_support.hpp"

using namespace hexgen;
using namespace hexgen_test;

TEST_CASE("box_surface is closed, outward, genus 0") {
    const SurfaceMesh s = box_surface(Point(0, 0, 0), Point(2, 1, 0.5), 4);
    const SurfaceTopology t = surface_topology(s);
    CHECK(t.manifold);
    CHECK(t.components == 1);
    CHECK(t.euler_total() == 2);
    SurfaceIndex idx(s, {.threads = 1});
    CHECK(idx.report().triangles_flipped == 0);
}

TEST_CASE("local thickness: a thin slab's faces have radius half the thickness, a cube has no thin part") {
    const double t = 0.1;
    const SurfaceMesh slab = box_surface(Point(0, 0, 0), Point(1, 1, t), 10);
    SurfaceIndex si(slab, {.threads = 2});
    const LocalThickness th = local_thickness(si, {.spread_rings = 0, .threads = 2});
    REQUIRE(th.radius.size() == slab.triangles.size());
    int big_face = 0, big_face_ok = 0;
    for (std::size_t i = 0; i < slab.triangles.size(); ++i) {
        const Vec3 n = si.triangle_normal(static_cast<Index>(i));
        if (std::abs(n.z()) < 0.9) continue;  // the two large faces only
        const auto& tr = slab.triangles[i];
        const Point c = (slab.points[tr[0]] + slab.points[tr[1]] + slab.points[tr[2]]) / 3.0;
        if (c.x() < 2 * t || c.x() > 1 - 2 * t || c.y() < 2 * t || c.y() > 1 - 2 * t) continue;  // away from the rim
        ++big_face;
        big_face_ok += std::abs(th.radius[i] - 0.5 * t) < 1e-6;
    }
    CHECK(big_face > 50);
    CHECK(big_face_ok == big_face);
    CHECK(th.min_radius <= 0.5 * t + 1e-9);
    CHECK(th.thin_triangles >= big_face);

    // a cube: balls are stopped by the neighbouring faces (perpendicular normals) before the opposite face
    // only where the centroid is nearer an edge than the half width; the opposite face gives radius 1/2
    const SurfaceMesh cube = box_surface(Point(0, 0, 0), Point(1, 1, 1), 2);
    SurfaceIndex ci(cube, {.threads = 1});
    const LocalThickness tc = local_thickness(ci, {.spread_rings = 0, .threads = 1});
    for (std::size_t i = 0; i < cube.triangles.size(); ++i) {
        CAPTURE(i);
        if (std::isfinite(tc.radius[i])) CHECK(tc.radius[i] == doctest::Approx(0.5).epsilon(1e-6));
    }
    // spreading one ring marks the neighbours of thin triangles too (never more than all of them)
    const LocalThickness ts = local_thickness(si, {.spread_rings = 1, .threads = 2});
    CHECK(ts.thin_triangles >= th.thin_triangles);
    CHECK(ts.min_radius == doctest::Approx(th.min_radius));
}
