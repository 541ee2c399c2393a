// Surface fit (quality/surface_fit.hpp) and the focused max-min sweep of optimize_worst (focus_band) on
// synthetic core + buffer meshes of analytic surfaces; the pipeline's smoothing stage on a sphere.
#include <hexgen/quality/improve.hpp>
#include <hexgen/quality/optimize.hpp>
#include <hexgen/quality/surface_fit.hpp>

#include <doctest/doctest.h>

#include <random>

#include "test_smooth_support.hpp"
#include "test_support.hpp"

using namespace hexgen;
using namespace hexgen_test;

namespace {
HexMesh sphere_mesh(double h, int layers = 1) {
    return build_buffer_mesh(SphereSurface{}, h, Point(-1.1, -1.1, -1.1), Point(1.1, 1.1, 1.1), layers);
}
double worst_distance(const HexMesh& m, const SphereSurface& s) {
    double w = 0;
    for (const auto& q : m.boundary)
        for (Index v : q.nodes) w = std::max(w, std::abs(s.signed_distance(m.points[v])));
    return w;
}
std::vector<Index> boundary_vertices(const HexMesh& m) {
    std::vector<Index> bv;
    for (const auto& q : m.boundary)
        for (Index v : q.nodes) bv.push_back(v);
    std::sort(bv.begin(), bv.end());
    bv.erase(std::unique(bv.begin(), bv.end()), bv.end());
    return bv;
}
/// A projector that sends every point to the origin: projecting onto it collapses the boundary.
struct PointSurface {
    SurfaceHit closest_point(const Point&) const { return {Point::Zero(), -1, 0.0}; }
};
}  // namespace

TEST_CASE("fit_boundary_to_surface puts boundary vertices held off the surface back on it, without inverting") {
    const SphereSurface sphere;
    HexMesh m = sphere_mesh(0.15);
    const std::vector<Index> bv = boundary_vertices(m);
    // hold every third boundary vertex 40% of the way back towards its inner neighbour (as a folding guard would)
    Index pushed = 0;
    for (std::size_t i = 0; i < bv.size(); i += 3) {
        m.points[bv[i]] *= 0.94;
        ++pushed;
    }
    REQUIRE(worst_distance(m, sphere) > 0.05);
    const QualityStats before = detail::stats_of(m, 1);
    REQUIRE(before.inverted == 0);
    SurfaceFitOptions fo;
    fo.threads = 2;
    const SurfaceFitReport r = fit_boundary_to_surface(m, sphere, fo);
    CHECK(r.off_before == pushed);
    CHECK(r.off_after == 0);
    CHECK_FALSE(r.reverted);
    CHECK(r.inverted_after == 0);
    CHECK(worst_distance(m, sphere) < 1e-9);
    CHECK(detail::stats_of(m, 1).inverted == 0);
}

TEST_CASE("fit_boundary_to_surface never leaves more inverted hexes than it found (restores instead)") {
    HexMesh m = sphere_mesh(0.2);
    const std::vector<Point> original = m.points;
    SurfaceFitOptions fo;
    fo.threads = 1;
    fo.untangle.max_passes = 4;
    const SurfaceFitReport r = fit_boundary_to_surface(m, PointSurface{}, fo);  // collapses the whole boundary
    CHECK(r.off_before > 0);
    CHECK(r.inverted_after_projection > 0);
    CHECK(r.inverted_after == 0);
    CHECK(detail::stats_of(m, 1).inverted == 0);
    CHECK((r.reverted || r.vertices_restored > 0));
    if (r.reverted) CHECK(m.points == original);
}

TEST_CASE("fit_boundary_to_surface keeps locked vertices where they are") {
    const SphereSurface sphere;
    HexMesh m = sphere_mesh(0.2);
    const std::vector<Index> bv = boundary_vertices(m);
    SurfaceFitOptions fo;
    fo.locked.assign(m.points.size(), 0);
    for (Index v : bv) m.points[v] *= 0.97;
    fo.locked[bv[0]] = 1;
    const Point held = m.points[bv[0]];
    const SurfaceFitReport r = fit_boundary_to_surface(m, sphere, fo);
    CHECK(r.off_before == static_cast<Index>(bv.size()) - 1);
    CHECK(m.points[bv[0]] == held);
    CHECK(std::abs(sphere.signed_distance(m.points[bv[1]])) < 1e-9);
}

TEST_CASE("optimize_worst focus mode (max-min sweep) raises the minimum, never inverts, any thread count") {
    // a 6^3 grid whose interior vertices are shaken: poor but valid hexes
    HexMesh g = grid_mesh(6, 6, 6, 1.0);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-0.22, 0.22);
    const detail::SmoothTopology t = detail::build_topology(g);
    for (Index v = 0; v < g.num_points(); ++v)
        if (!t.on_boundary[v]) g.points[v] += Vec3(u(rng), u(rng), u(rng));
    const QualityStats before = detail::stats_of(g, 1);
    REQUIRE(before.inverted == 0);
    REQUIRE(before.min < 0.6);
    OptimizeOptions o;
    o.threshold = 0.9;
    o.mean_weight = 0.0;
    o.focus_band = 0.1;
    o.steps_per_visit = 2;
    o.max_passes = 60;
    o.move_boundary = false;
    o.threads = 1;
    HexMesh a = g, b = g;
    const OptimizeReport ra = optimize_worst(a, detail::NoSurface{}, o);
    o.threads = 2;
    const OptimizeReport rb = optimize_worst(b, detail::NoSurface{}, o);
    const QualityStats sa = detail::stats_of(a, 1);
    CHECK(sa.inverted == 0);
    CHECK(sa.min > before.min + 0.2);
    CHECK(sa.min > 0.7);
    CHECK(ra.passes > 1);
    CHECK(ra.passes == rb.passes);
    CHECK(a.points == b.points);
    // a plain (unfocused) run with the same pass budget ends lower or equal
    OptimizeOptions plain = o;
    plain.focus_band = 0.0;
    plain.mean_weight = 1.0;
    plain.max_passes = 4;
    HexMesh c = g;
    optimize_worst(c, detail::NoSurface{}, plain);
    MESSAGE("focus min " << sa.min << ", plain (4 passes, mean-aware) min " << detail::stats_of(c, 1).min);
}

TEST_CASE("improve_quality with surface fit and max-min sweep: sphere buffer mesh held off the surface") {
    const SphereSurface sphere;
    HexMesh m = sphere_mesh(0.12);
    const std::vector<Index> bv = boundary_vertices(m);
    for (std::size_t i = 0; i < bv.size(); i += 2) m.points[bv[i]] *= 0.95;
    ImproveOptions o;
    o.fit_to_surface = true;
    o.run_max_min = true;
    o.threads = 2;
    HexMesh plain = m;
    const ImproveReport r = improve_quality(m, sphere, o);
    CHECK(r.fit.ran);
    CHECK(r.fit_report.off_before > 0);
    CHECK(r.max_min.ran);
    CHECK(r.inverted_remaining == 0);
    CHECK(r.after.min >= 0.5);
    CHECK(worst_distance(m, sphere) < 1e-6);
    CHECK(r.max_min.quality.min >= r.optimize.quality.min);
    ImproveOptions p;  // without the fit, the vertices held off stay off (or the minimum is lower)
    p.threads = 2;
    const ImproveReport rp = improve_quality(plain, sphere, p);
    MESSAGE("with fit+max-min: min " << r.after.min << " mean " << r.after.mean << " dist " << worst_distance(m, sphere)
                                     << "; without: min " << rp.after.min << " mean " << rp.after.mean << " dist "
                                     << worst_distance(plain, sphere));
}
