// Tests of the feature-aware core boundary smoothing (features/feature_core_constraint.hpp).
#include <doctest/doctest.h>

#include <cmath>

#include <hexgen/boundary/core_boundary_smooth.hpp>
#include <hexgen/features/detect_features.hpp>
#include <hexgen/features/feature_core_constraint.hpp>
#include <hexgen/geometry/surface_index.hpp>
#include <hexgen/quality/scaled_jacobian.hpp>

#include "../boundary/analytic_surfaces.hpp"
#include "box_triangles.hpp"

using namespace hexgen;

namespace {
// the unit box [0,1]^3 as 12 outward triangles
SurfaceMesh unit_box() { return hexgen_test::box_triangles(1, 1, 1); }
constexpr int n = 6;
constexpr double lo = 0.1, h = 0.8 / n;
// an n^3 grid of hexes over [lo, 1-lo]^3 (a core inside the box), every point jittered by up to 0.1 h
// (deterministically), boundary computed
HexMesh jittered_core() {
    HexMesh m = hexgen_test::uniform_grid(Point(lo, lo, lo), h, {n, n, n});
    for (int k = 0; k <= n; ++k)
        for (int j = 0; j <= n; ++j)
            for (int i = 0; i <= n; ++i) {
                const double a = 0.1 * h * std::sin(12.9898 * i + 78.233 * j + 37.719 * k);
                const double b = 0.1 * h * std::sin(4.1414 * i + 17.17 * j + 93.31 * k);
                const double c = 0.1 * h * std::sin(63.7 * i + 2.718 * j + 11.1 * k);
                m.points[i + (n + 1) * (j + (n + 1) * k)] += Point(a, b, c);
            }
    compute_boundary(m);
    return m;
}
// how many of i, j, k of grid point v lie on the grid's outer layer (0 interior / face, 2 edge, 3 corner)
int outer(Index v) {
    const int i = v % (n + 1), j = (v / (n + 1)) % (n + 1), k = v / ((n + 1) * (n + 1));
    return (i == 0 || i == n) + (j == 0 || j == n) + (k == 0 || k == n);
}
}  // namespace

TEST_CASE("feature core constraint: core corners fixed, core edges slide along the box edges, the rest free") {
    const SurfaceMesh box = unit_box();
    const SurfaceIndex index(box);
    const FeatureSet fs = detect_features(box);
    REQUIRE(fs.curves.size() == 12);
    REQUIRE(fs.corners.size() == 8);
    HexMesh core = jittered_core();
    REQUIRE(core.hexes.size() == static_cast<std::size_t>(n * n * n));
    for (Index hI = 0; hI < core.num_hexes(); ++hI) REQUIRE(scaled_jacobian(core.corners(hI)) > 0.5);
    const FeatureCoreConstraint c(core, index, fs, h, {.curve_radius = 1.0, .corner_radius = 1.5});
    CHECK(c.fixed() == 8);
    CHECK(c.sliding() == 12 * (n - 1));
    for (Index v = 0; v < core.num_points(); ++v) {
        const int o = outer(v);
        if (o == 3) CHECK(c.kind(v) == FeatureCoreConstraint::Kind::fixed);
        else if (o == 2) CHECK(c.kind(v) == FeatureCoreConstraint::Kind::slide);
        else CHECK(c.kind(v) == FeatureCoreConstraint::Kind::free);
    }
    // slide off: the edge vertices are fixed too
    const FeatureCoreConstraint fixed_only(core, index, fs, h, {.curve_radius = 1.0, .corner_radius = 1.5, .slide = false});
    CHECK(fixed_only.fixed() == 8 + 12 * (n - 1));
    CHECK(fixed_only.sliding() == 0);
    // bad input is an error
    CHECK_THROWS_AS(FeatureCoreConstraint(core, index, fs, 0.0), Error);
    CHECK_THROWS_AS(FeatureCoreConstraint(core, index, fs, h, {.curve_radius = -1}), Error);
}

TEST_CASE("core boundary smoothing with the feature constraint keeps the core's edges and corners") {
    const SurfaceMesh box = unit_box();
    const SurfaceIndex index(box);
    const FeatureSet fs = detect_features(box);
    const HexMesh start = jittered_core();
    // the edge direction of an edge vertex: the grid axis along which it is not on the outer layer
    auto axis = [](Index v) {
        const int i = v % (n + 1), j = (v / (n + 1)) % (n + 1);
        if (i != 0 && i != n) return Vec3(1, 0, 0);
        if (j != 0 && j != n) return Vec3(0, 1, 0);
        return Vec3(0, 0, 1);
    };
    // without the constraint, the umbrella steps move the core's edge vertices across their edge (rounding it)
    {
        HexMesh m = start;
        REQUIRE(smooth_core_boundary(m, {.rounds = 5}).moves > 0);
        double across = 0;
        for (Index v = 0; v < m.num_points(); ++v)
            if (outer(v) >= 2) across = std::max(across, (m.points[v] - start.points[v]).cross(axis(v)).norm());
        CHECK(across > 0.05 * h);
    }
    // with it (plain and distance-guarded): corners stay, edge vertices move only along their edge
    for (const bool guarded : {false, true}) {
        CAPTURE(guarded);
        HexMesh m = start;
        const FeatureCoreConstraint c(m, index, fs, h, {.curve_radius = 1.0, .corner_radius = 1.5});
        const CoreSmoothReport r = guarded ? smooth_core_boundary(m, {.rounds = 5}, index, c)
                                           : smooth_core_boundary(m, {.rounds = 5}, detail::NoSurfaceGuard{}, c);
        CHECK(r.moves > 0);
        double across = 0, along = 0;
        Index corners_moved = 0, free_moved = 0;
        for (Index v = 0; v < m.num_points(); ++v) {
            const Vec3 d = m.points[v] - start.points[v];
            if (outer(v) == 3) corners_moved += d.norm() > 0 ? 1 : 0;
            else if (outer(v) == 2) across = std::max(across, d.cross(axis(v)).norm()), along = std::max(along, d.norm());
            else free_moved += d.norm() > 0 ? 1 : 0;
        }
        CHECK(corners_moved == 0);
        // the tangent comes from the surface's edge; the jitter leaves the core's edge within 0.2 h of parallel
        CHECK(across <= 1e-12);
        CHECK(free_moved > 0);
        if (!guarded) CHECK(along > 0);
        for (Index hI = 0; hI < m.num_hexes(); ++hI) CHECK(scaled_jacobian(m.corners(hI)) > 0);
    }
}
