// Joint optimisation of the worst hexes' corners (quality/patch_optimize.hpp) and its step in improve_quality.
#include <hexgen/quality/improve.hpp>
#include <hexgen/quality/optimize.hpp>
#include <hexgen/quality/patch_optimize.hpp>

#include <doctest/doctest.h>

#include <random>

#include "test_smooth_support.hpp"
#include "test_support.hpp"

using namespace hexgen;
using namespace hexgen_test;

namespace {
HexMesh sphere_mesh(double h) {
    return build_buffer_mesh(SphereSurface{}, h, Point(-1.1, -1.1, -1.1), Point(1.1, 1.1, 1.1), 1);
}
QualityStats stats(const HexMesh& m) { return detail::stats_of(m, 1); }

}  // namespace

TEST_CASE("optimize_patches: a perfect grid does not move") {
    HexMesh m = grid_mesh(3, 3, 3);
    const std::vector<Point> before = m.points;
    detail::NoSurface none;
    const PatchOptimizeReport r = optimize_patches(m, none);
    CHECK(r.patches == 0);
    CHECK(m.points == before);
}

TEST_CASE("optimize_patches raises the minimum of a shaken grid and never inverts a hex") {
    HexMesh m = shaken_grid(5, 3, 0.3);
    const QualityStats s0 = stats(m);
    REQUIRE(s0.inverted == 0);
    REQUIRE(s0.min < 0.6);
    detail::NoSurface none;
    PatchOptimizeOptions o;
    o.threads = 1;
    const PatchOptimizeReport r = optimize_patches(m, none, o);
    const QualityStats s1 = stats(m);
    CHECK(r.patches > 0);
    CHECK(r.improved > 0);
    CHECK(r.vertices_moved > 0);
    CHECK(s1.min > s0.min + 0.05);
    CHECK(s1.inverted == 0);
    // the boundary (no surface given) stays fixed
    const HexMesh g = grid_mesh(5, 5, 5);
    detail::ensure_boundary(m);
    const detail::SmoothTopology t = detail::build_topology(m);
    for (Index v = 0; v < m.num_points(); ++v)
        if (t.on_boundary[v]) CHECK(m.points[v] == g.points[v]);
}

TEST_CASE("optimize_patches: locked vertices stay, results do not depend on the thread count") {
    HexMesh a = shaken_grid(5, 7, 0.3), b = a;
    std::vector<std::uint8_t> locked(a.points.size(), 0);
    for (std::size_t i = 0; i < locked.size(); i += 3) locked[i] = 1;
    const std::vector<Point> before = a.points;
    detail::NoSurface none;
    PatchOptimizeOptions o;
    o.locked = locked;
    o.threads = 1;
    optimize_patches(a, none, o);
    o.threads = 2;
    optimize_patches(b, none, o);
    CHECK(a.points == b.points);
    for (std::size_t i = 0; i < locked.size(); ++i)
        if (locked[i]) CHECK(a.points[i] == before[i]);
}

TEST_CASE("optimize_patches after optimize_worst on a sphere: minimum kept or raised, boundary near the surface") {
    const SphereSurface sphere;
    HexMesh m = sphere_mesh(0.12);
    OptimizeOptions oo;
    oo.threads = 2;
    optimize_worst(m, sphere, oo);
    const QualityStats s0 = stats(m);
    for (double offset : {0.0, 0.15}) {
        HexMesh w = m;
        PatchOptimizeOptions o;
        o.threads = 2;
        o.max_offset = offset;
        optimize_patches(w, sphere, o);
        const QualityStats s1 = stats(w);
        CHECK(s1.min >= s0.min);
        CHECK(s1.inverted == 0);
        double worst = 0.0;
        for (const auto& q : w.boundary)
            for (Index v : q.nodes) worst = std::max(worst, std::abs(sphere.signed_distance(w.points[v])));
        CHECK(worst <= (offset > 0 ? 0.15 * 0.12 * 1.5 : 1e-9));  // edge lengths near the surface are ~h
    }
}

TEST_CASE("improve_quality: the patch step runs after the max-min sweep and keeps its minimum") {
    const SphereSurface sphere;
    HexMesh m = sphere_mesh(0.12);
    ImproveOptions o;
    o.threads = 2;
    o.run_max_min = true;
    o.run_patch = true;
    o.patch.max_offset = 0.15;
    o.patch_moves_sharp = true;
    o.max_seconds = 0;
    const ImproveReport r = improve_quality(m, sphere, o);
    CHECK(r.patch.ran);
    CHECK(r.patch.quality.min >= r.max_min.quality.min);
    CHECK(r.after.min >= r.patch.quality.min - 1e-12);  // polish and repair do not undo it
    CHECK(r.inverted_remaining == 0);
    CHECK(r.status != ImproveStatus::inverted_remaining);
}

TEST_CASE("optimize_patches with star: the worst corner's neighbours move too; min raised, thread-independent") {
    // lock every corner of every hex but the star of one interior vertex's neighbours: with the hex's own
    // corners all locked the plain patch has nothing to move, the star patch moves the corner's neighbours
    HexMesh a = shaken_grid(5, 11, 0.3);
    const QualityStats s0 = stats(a);
    REQUIRE(s0.inverted == 0);
    detail::NoSurface none;
    PatchOptimizeOptions o;
    o.threads = 1;
    o.star = true;
    HexMesh plain = a;
    PatchOptimizeOptions po = o;
    po.star = false;
    optimize_patches(plain, none, po);
    HexMesh b = a;
    const PatchOptimizeReport r = optimize_patches(a, none, o);
    o.threads = 2;
    optimize_patches(b, none, o);
    CHECK(a.points == b.points);
    const QualityStats s1 = stats(a);
    CHECK(r.improved > 0);
    CHECK(s1.inverted == 0);
    CHECK(s1.min > s0.min + 0.05);
    CHECK(s1.min >= stats(plain).min - 0.05);  // not worse than the plain patch by more than noise

    // the star of a locked corner: all corners of the worst hex locked, only the star can move anything
    HexMesh c = shaken_grid(5, 11, 0.3);
    std::vector<double> q;
    detail::all_hex_quality(c, q, 1);
    const Index worst = static_cast<Index>(std::min_element(q.begin(), q.end()) - q.begin());
    std::vector<std::uint8_t> locked(c.points.size(), 0);
    for (Index v : c.hexes[worst]) locked[v] = 1;
    PatchOptimizeOptions lo = po;
    lo.locked = locked;
    lo.max_passes = 1;
    lo.max_hexes_per_pass = 1;  // the worst hex only
    HexMesh c_plain = c, c_star = c;
    optimize_patches(c_plain, none, lo);
    CHECK(c_plain.points == c.points);  // nothing of it can move
    lo.star = true;
    const PatchOptimizeReport rs = optimize_patches(c_star, none, lo);
    CHECK(rs.vertices_moved > 0);
    for (Index v : c.hexes[worst]) CHECK(c_star.points[v] == c.points[v]);
    CHECK(stats(c_star).inverted == 0);
}

TEST_CASE("improve_quality: the star step runs after the patch step and keeps its minimum") {
    const SphereSurface sphere;
    HexMesh m = sphere_mesh(0.12);
    ImproveOptions o;
    o.threads = 2;
    o.run_max_min = true;
    o.run_patch = true;
    o.run_star = true;
    o.patch.max_offset = o.star.max_offset = 0.5;
    o.patch.offset_below = o.star.offset_below = 0.6;
    o.patch_moves_sharp = true;
    o.max_seconds = 0;
    const ImproveReport r = improve_quality(m, sphere, o);
    CHECK(r.star.ran);
    CHECK(r.star.quality.min >= r.patch.quality.min);
    CHECK(r.after.min >= r.star.quality.min - 1e-12);
    CHECK(r.inverted_remaining == 0);
}
