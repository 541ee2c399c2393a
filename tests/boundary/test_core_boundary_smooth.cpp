#include <doctest/doctest.h>

#include <hexgen/boundary/core_boundary_smooth.hpp>
#include <hexgen/boundary/surface_topology.hpp>
#include <hexgen/quality/scaled_jacobian.hpp>

#include <map>

#include "analytic_surfaces.hpp"

using namespace hexgen;
using namespace hexgen_test;

namespace {
/// The cells (i, j, k) of an n x n x n unit grid with lo <= i + j + k <= hi, boundary computed.
HexMesh diagonal_band(int n, int lo, int hi) {
    HexMesh g = uniform_grid(Point(0, 0, 0), 1.0, {n, n, n});
    HexMesh m;
    m.points = g.points;
    for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i)
                if (i + j + k >= lo && i + j + k <= hi) m.hexes.push_back(g.hexes[i + n * (j + n * k)]);
    compute_boundary(m);
    return m;
}
/// A staircase: the cells (i, j, k) of an 8 x 8 x 8 grid with i + j + k < 12, boundary computed.
HexMesh staircase() { return diagonal_band(8, 0, 11); }
/// Sum over boundary edges of 1 - cos(angle between the normals of the two boundary quads at the edge).
double roughness(const HexMesh& m) {
    std::map<std::pair<Index, Index>, std::vector<Vec3>> at;
    for (const BoundaryQuad& q : m.boundary) {
        const auto& P = m.points;
        const Vec3 n = (P[q.nodes[2]] - P[q.nodes[0]]).cross(P[q.nodes[3]] - P[q.nodes[1]]).normalized();
        for (int k = 0; k < 4; ++k) at[std::minmax(q.nodes[k], q.nodes[(k + 1) % 4])].push_back(n);
    }
    double r = 0;
    for (const auto& [e, ns] : at)
        if (ns.size() == 2) r += 1 - ns[0].dot(ns[1]);
    return r;
}
double worst(const HexMesh& m) {
    double w = 1;
    for (Index h = 0; h < m.num_hexes(); ++h) w = std::min(w, scaled_jacobian(m.corners(h)));
    return w;
}
}  // namespace

TEST_CASE("core boundary smoothing: only boundary vertices move, hexes stay above the bound, steps flatten") {
    HexMesh m = staircase();
    const HexMesh before = m;
    REQUIRE(boundary_topology(m).manifold);
    // off: nothing moves
    CHECK(smooth_core_boundary(m, {.rounds = 0}).moves == 0);
    CHECK(m.points == before.points);
    const CoreSmoothReport r = smooth_core_boundary(m, {.rounds = 5, .step = 0.5, .min_quality = 0.2});
    CHECK(r.moves > 0);
    CHECK(r.rounds >= 1);
    CHECK(r.rounds <= 5);
    std::vector<std::uint8_t> on_boundary(m.points.size(), 0);
    for (const BoundaryQuad& q : m.boundary)
        for (Index v : q.nodes) on_boundary[v] = 1;
    Index moved = 0;
    for (std::size_t v = 0; v < m.points.size(); ++v) {
        const bool same = m.points[v] == before.points[v];
        if (!on_boundary[v]) CHECK(same);
        moved += !same;
    }
    CHECK(moved > 0);
    CHECK(worst(m) >= 0.2 - 1e-12);  // every hex was a unit cube (1.0): the bound holds
    CHECK(m.hexes == before.hexes);
    // the steps flatten: neighbouring boundary quads turn less against each other
    const double r0 = roughness(before), r1 = roughness(m);
    MESSAGE("roughness " << r0 << " -> " << r1);
    CHECK(r1 < 0.8 * r0);
    CHECK_THROWS_AS(smooth_core_boundary(m, {.rounds = 1, .step = 0}), Error);
}

namespace {
/// A stand-in surface for the guard: the plane x + y + z = level (12.5: beside the 8-grid staircase's steps).
struct DiagonalPlane {
    struct Foot {
        Point point;
        double distance;
    };
    Vec3 n = Vec3(1, 1, 1).normalized();
    double level = 12.5;
    Foot closest_point(const Point& p) const {
        const double s = p.dot(n) - level / std::sqrt(3.0);
        return {p - s * n, std::abs(s)};
    }
};
}  // namespace

TEST_CASE("core boundary smoothing with a surface: no vertex ends farther than its farthest neighbour, feet slide little") {
    HexMesh m = staircase();
    const HexMesh before = m;
    const DiagonalPlane plane;
    double far0 = 0;
    for (const BoundaryQuad& q : m.boundary)
        for (Index v : q.nodes) far0 = std::max(far0, plane.closest_point(before.points[v]).distance);
    const CoreSmoothReport r = smooth_core_boundary(m, {.rounds = 10, .max_slide = 0.5}, plane);
    CHECK(r.moves > 0);
    double far1 = 0, slide = 0;
    for (const BoundaryQuad& q : m.boundary)
        for (Index v : q.nodes) {
            far1 = std::max(far1, plane.closest_point(m.points[v]).distance);
            slide = std::max(slide, (plane.closest_point(m.points[v]).point - plane.closest_point(before.points[v]).point).norm());
        }
    CHECK(far1 <= far0 + 1e-12);  // nothing left the reach of the farthest vertex
    // edges stay about 1 long (at most sqrt(2) after the moves): half the mean edge at most
    CHECK(slide <= 0.5 * std::sqrt(2.0) + 1e-12);
    CHECK(roughness(m) < roughness(before));  // the steps still flatten
    CHECK(worst(m) >= 0.2 - 1e-12);
    // the guard refuses moves the plain smoothing makes
    HexMesh plain = before;
    CHECK(smooth_core_boundary(plain, {.rounds = 10}).moves > r.moves);
}

TEST_CASE("core boundary smoothing: the same points on 1 and 2 threads (levels run in parallel), plain and guarded") {
    // a staircase big enough for the threads to split its levels (several thousand movable vertices)
    const HexMesh m = diagonal_band(32, 0, 47);
    const DiagonalPlane plane{.level = 48.5};  // beside the steps
    for (const bool guarded : {false, true}) {
        HexMesh a = m, b = m;
        const CoreSmoothOptions o1{.rounds = 6, .threads = 1}, o2{.rounds = 6, .threads = 2};
        const CoreSmoothReport r1 = guarded ? smooth_core_boundary(a, o1, plane) : smooth_core_boundary(a, o1);
        const CoreSmoothReport r2 = guarded ? smooth_core_boundary(b, o2, plane) : smooth_core_boundary(b, o2);
        CHECK(r1.moves > 1000);
        CHECK(r1.moves == r2.moves);
        CHECK(r1.rounds == r2.rounds);
        bool same = true;
        for (std::size_t v = 0; v < a.points.size(); ++v) same = same && a.points[v] == b.points[v];
        CHECK(same);
        CHECK(worst(b) >= 0.2 - 1e-12);
    }
}

namespace {
/// A one-cell-thick stepped sheet: the cells (i, j, k) of an 8 x 8 x 8 grid with 11 <= i + j + k <= 12. No
/// vertex has all eight cells around it, so no hex has an interior vertex: the whole core is "one cell thick".
HexMesh stepped_sheet() { return diagonal_band(8, 11, 12); }
}  // namespace

TEST_CASE("core boundary smoothing with a surface: a one-cell-thick core moves only within thin_rise of its distance") {
    const HexMesh before = stepped_sheet();
    REQUIRE(before.num_hexes() > 50);
    const DiagonalPlane plane;  // x + y + z = 12.5: through the sheet, vertices on both sides
    std::vector<std::uint8_t> on_boundary(before.points.size(), 0);
    for (const BoundaryQuad& q : before.boundary)
        for (Index v : q.nodes) on_boundary[v] = 1;
    // thin vertices held (thin_rise < 0, the rule before 2026-12-22 11:00): nothing moves
    HexMesh held = before;
    CHECK(smooth_core_boundary(held, {.rounds = 10, .thin_rise = -1}, plane).moves == 0);
    CHECK(held.points == before.points);
    // thin_rise = 0: the thin vertices move, none ends farther from the surface than it started
    for (double rise : {0.0, 0.25}) {
        HexMesh m = before;
        const CoreSmoothReport r = smooth_core_boundary(m, {.rounds = 1, .thin_rise = rise}, plane);
        CAPTURE(rise);
        CHECK(r.moves > 0);
        double worst_rise = -1e9;
        for (std::size_t v = 0; v < m.points.size(); ++v) {
            if (!on_boundary[v]) {
                CHECK(m.points[v] == before.points[v]);
                continue;
            }
            // edges are 1 long before the (single) round: the bound is rise unit edges
            worst_rise = std::max(worst_rise, plane.closest_point(m.points[v]).distance -
                                                  plane.closest_point(before.points[v]).distance);
        }
        CHECK(worst_rise <= 1.5 * rise + 1e-12);  // (neighbours moved before it: its edges are at most 1.5 long)
        CHECK(worst(m) >= 0.2 - 1e-12);
    }
    // the more it may rise, the more moves are accepted
    HexMesh a = before, b = before;
    CHECK(smooth_core_boundary(a, {.rounds = 1, .thin_rise = 0.0}, plane).moves <
          smooth_core_boundary(b, {.rounds = 1, .thin_rise = 1.0}, plane).moves);
}
