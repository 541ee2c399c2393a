// Geometric flow, worst-element optimisation and the improve_quality stage on synthetic core + buffer meshes
// of analytic surfaces (sphere, ellipsoid, torus).
#include <hexgen/geometry/surface_index.hpp>
#include <hexgen/pipeline/builtin_surface.hpp>
#include <hexgen/pipeline/stages/smooth_stage.hpp>
#include <hexgen/quality/geometric_flow.hpp>
#include <hexgen/quality/improve.hpp>
#include <hexgen/quality/optimize.hpp>

#include <doctest/doctest.h>

#include <random>
#include <string>

#include "test_smooth_support.hpp"
#include "test_support.hpp"

using namespace hexgen;
using namespace hexgen_test;

namespace {
HexMesh sphere_mesh(double h, int layers = 1) {
    return build_buffer_mesh(SphereSurface{}, h, Point(-1.1, -1.1, -1.1), Point(1.1, 1.1, 1.1), layers);
}
QualityStats stats(const HexMesh& m) { return detail::stats_of(m, 1); }

template <class S>
void check_boundary_on_surface(const HexMesh& m, const S& s, double tol) {
    double worst = 0;
    for (const auto& q : m.boundary)
        for (Index v : q.nodes) worst = std::max(worst, std::abs(s.signed_distance(m.points[v])));
    CHECK(worst <= tol);
}
}  // namespace

TEST_CASE("synthetic buffer mesh: projected boundary leaves poor hexes to improve") {
    const HexMesh m = sphere_mesh(0.1);
    const QualityStats s = stats(m);
    CHECK(s.hexes > 3000);
    CHECK(s.inverted == 0);
    CHECK(s.min < 0.2);  // the projection makes poor buffer hexes
    CHECK(faces_conforming(m));
}

TEST_CASE("geometric flow never lowers the minimum scaled Jacobian and keeps the boundary on the surface") {
    const SphereSurface sphere;
    HexMesh m = sphere_mesh(0.1);
    const QualityStats s0 = stats(m);
    GeometricFlowOptions o;
    o.threads = 2;
    const GeometricFlowReport r = geometric_flow(m, sphere, o);
    const QualityStats s1 = stats(m);
    CHECK(r.iterations >= 1);
    CHECK(r.vertices_moved > 0);
    CHECK(s1.min >= s0.min);
    CHECK(s1.mean > s0.mean);
    CHECK(s1.inverted == 0);
    check_boundary_on_surface(m, sphere, 1e-9);
}

TEST_CASE("geometric flow with a refused move: a perfect grid does not move") {
    HexMesh m = grid_mesh(4, 4, 4);
    const std::vector<Point> before = m.points;
    GeometricFlowOptions o;
    o.active_below = 1.1;  // everything active
    detail::NoSurface none;
    geometric_flow(m, none, o);
    for (std::size_t i = 0; i < before.size(); ++i) CHECK((m.points[i] - before[i]).norm() < 1e-12);
}

TEST_CASE("optimize_worst raises the minimum above the threshold on a sphere mesh") {
    const SphereSurface sphere;
    HexMesh m = sphere_mesh(0.1);
    const QualityStats s0 = stats(m);
    OptimizeOptions o;
    o.threads = 2;
    const OptimizeReport r = optimize_worst(m, sphere, o);
    const QualityStats s1 = stats(m);
    CHECK(r.initial_worklist > 0);
    CHECK(r.vertices_moved > 0);
    CHECK(s1.min > s0.min);
    CHECK(s1.min >= 0.5);
    CHECK(s1.inverted == 0);
    check_boundary_on_surface(m, sphere, 1e-9);
}

TEST_CASE("optimize_worst moves an interior vertex of a distorted grid back towards the centre") {
    HexMesh m = grid_mesh(2, 2, 2);
    const Index centre = 1 + 3 * (1 + 3 * 1);
    m.points[centre] += Vec3(0.35, 0.3, -0.25);
    const double q0 = stats(m).min;
    OptimizeOptions o;
    o.threshold = 0.99;
    o.clip = 1.0;
    o.max_passes = 30;
    o.steps_per_visit = 20;
    detail::NoSurface none;  // boundary fixed
    optimize_worst(m, none, o);
    CHECK(stats(m).min > q0);
    CHECK(stats(m).min > 0.95);
    CHECK((m.points[centre] - Point(1, 1, 1)).norm() < 0.1);
}

TEST_CASE("improve_quality: sphere, ellipsoid and torus reach the targets") {
    struct Case {
        const char* name;
        HexMesh mesh;
    };
    const SphereSurface sphere;
    const EllipsoidSurface ellipsoid;
    const TorusSurface torus;
    auto check = [](const char* name, HexMesh& m, const auto& surface) {
        const double dev0 = boundary_deviation(m, surface);
        ImproveOptions o;
        o.threads = 2;
        const ImproveReport r = improve_quality(m, surface, o);
        const double dev1 = boundary_deviation(m, surface);
        INFO(std::string(name) << ": min " << r.before.min << " -> " << r.after.min << ", mean " << r.before.mean << " -> " << r.after.mean
                  << ", deviation " << dev0 << " -> " << dev1);
        CHECK(r.status == ImproveStatus::ok);
        CHECK(r.inverted_remaining == 0);
        CHECK(r.after.inverted == 0);
        CHECK(r.after.degenerate == 0);
        CHECK(r.after.min >= 0.5);
        CHECK(r.after.min > r.before.min);
        CHECK(r.after.mean > r.before.mean);
        CHECK(r.after.below_0_5 == 0);
        CHECK(r.off_surface_vertices == 0);
        CHECK(dev1 <= 1.10 * dev0);
        CHECK(r.deviation_after <= 1.051 * r.deviation_before);
        CHECK(r.vertices_moved > 0);
        check_boundary_on_surface(m, surface, 1e-7);
    };
    {
        HexMesh m = sphere_mesh(0.12);
        check("sphere", m, sphere);
    }
    {
        HexMesh m = build_buffer_mesh(ellipsoid, 0.08, Point(-1.1, -0.8, -0.6), Point(1.1, 0.8, 0.6), 1);
        check("ellipsoid", m, ellipsoid);
    }
    {
        HexMesh m = build_buffer_mesh(torus, 0.09, Point(-1.5, -1.5, -0.5), Point(1.5, 1.5, 0.5), 1);
        check("torus", m, torus);
    }
    {
        HexMesh m = sphere_mesh(0.15, 2);  // two buffer layers
        check("sphere, 2 layers", m, sphere);
    }
}

TEST_CASE("improve_quality is deterministic: same mesh on 1 and 2 threads") {
    const TorusSurface torus;
    HexMesh a = build_buffer_mesh(torus, 0.1, Point(-1.5, -1.5, -0.5), Point(1.5, 1.5, 0.5), 1);
    HexMesh b = a;
    ImproveOptions o;
    o.threads = 1;
    const ImproveReport ra = improve_quality(a, torus, o);
    o.threads = 2;
    const ImproveReport rb = improve_quality(b, torus, o);
    REQUIRE(a.points.size() == b.points.size());
    bool same = true;
    for (std::size_t i = 0; i < a.points.size(); ++i) same &= a.points[i] == b.points[i];
    CHECK(same);
    CHECK(a.hexes == b.hexes);
    CHECK(ra.after.min == rb.after.min);
    CHECK(ra.after.mean == rb.after.mean);
    CHECK(ra.flow_report.moves == rb.flow_report.moves);
}

TEST_CASE("improve_quality keeps locked vertices and sharp box edges in place") {
    // a 4x4x4 grid filling the box [-1,1]^3 with a few boundary vertices pushed along the faces
    const BoxSurface box{1.0};
    HexMesh m = grid_mesh(4, 4, 4, 0.5, Point(-1, -1, -1));
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-0.12, 0.12);
    for (auto& p : m.points)
        for (int i = 0; i < 3; ++i)
            if (std::abs(std::abs(p[i]) - 1.0) > 1e-9) p[i] += u(rng);
    const std::vector<Point> before = m.points;
    ImproveOptions o;
    o.pillow = PillowMode::never;
    o.locked.assign(m.points.size(), 0);
    o.locked[5] = 1;
    const ImproveReport r = improve_quality(m, box, o);
    CHECK(r.inverted_remaining == 0);
    CHECK(m.points[5] == before[5]);
    // vertices on box edges (two coordinates at +-1) are sharp and stay
    for (std::size_t i = 0; i < before.size(); ++i) {
        int on = 0;
        for (int k = 0; k < 3; ++k) on += std::abs(std::abs(before[i][k]) - 1.0) < 1e-9;
        if (on >= 2) CHECK(m.points[i] == before[i]);
    }
    CHECK(r.after.min >= r.before.min);
    CHECK(r.after.min > 0.8);
}

TEST_CASE("improve_quality with smooth_moves_sharp: caller's locks hold, nothing inverts, deterministic") {
    // the grid of the test above: without the option its box-edge vertices are sharp and stay; with it the flow
    // and optimisation steps may move them (on the box), the caller's lock still holds, nothing inverts
    const BoxSurface box{1.0};
    HexMesh m0 = grid_mesh(4, 4, 4, 0.5, Point(-1, -1, -1));
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-0.15, 0.15);
    for (auto& p : m0.points) {
        int on = 0;
        for (int k = 0; k < 3; ++k) on += std::abs(std::abs(p[k]) - 1.0) < 1e-9;
        for (int i = 0; i < 3; ++i)
            if (std::abs(std::abs(p[i]) - 1.0) > 1e-9) p[i] += (on >= 2 ? 0.3 : 1.0) * u(rng);
    }
    ImproveOptions o;
    o.pillow = PillowMode::never;
    o.locked.assign(m0.points.size(), 0);
    o.locked[5] = 1;
    o.smooth_moves_sharp = true;
    HexMesh a = m0, b = m0;
    o.threads = 1;
    const ImproveReport ra = improve_quality(a, box, o);
    o.threads = 2;
    const ImproveReport rb = improve_quality(b, box, o);
    CHECK(ra.inverted_remaining == 0);
    CHECK(rb.inverted_remaining == 0);
    CHECK(a.points[5] == m0.points[5]);
    CHECK(ra.after.min >= ra.before.min);
    CHECK(ra.locked_vertices > 1);  // sharp-turn vertices are found (they hold for the untangling and the fit)
    bool same = a.points.size() == b.points.size();
    for (std::size_t i = 0; same && i < a.points.size(); ++i) same = a.points[i] == b.points[i];
    CHECK(same);
    // every boundary vertex that moved is still on the box
    for (std::size_t i = 0; i < m0.points.size(); ++i)
        if (a.points[i] != m0.points[i]) {
            int on = 0;
            for (int k = 0; k < 3; ++k) on += std::abs(std::abs(m0.points[i][k]) - 1.0) < 1e-9;
            if (on >= 1) CHECK(std::abs(box.signed_distance(a.points[i])) < 1e-9);
        }
    // with no sharp-turn locks (feature angle 180) the option changes nothing: only the caller's locks are left
    {
        ImproveOptions p = o;
        p.feature_angle_deg = 180.0;
        HexMesh d = m0, e = m0;
        p.smooth_moves_sharp = true;
        improve_quality(d, box, p);
        p.smooth_moves_sharp = false;
        improve_quality(e, box, p);
        CHECK(d.points == e.points);
        CHECK(d.points[5] == m0.points[5]);
    }
    // without the option the same input keeps them
    HexMesh c = m0;
    o.smooth_moves_sharp = false;
    improve_quality(c, box, o);
    for (std::size_t i = 0; i < m0.points.size(); ++i) {
        int on = 0;
        for (int k = 0; k < 3; ++k) on += std::abs(std::abs(m0.points[i][k]) - 1.0) < 1e-9;
        if (on >= 2) CHECK(c.points[i] == m0.points[i]);
    }
}

TEST_CASE("improve_quality reports the time budget and progress, and cancels") {
    HexMesh m = sphere_mesh(0.2);
    ImproveOptions o;
    int calls = 0;
    o.progress.user = &calls;
    o.progress.callback = [](void* u, std::string_view, double) {
        ++*static_cast<int*>(u);
        return true;
    };
    const ImproveReport r = improve_quality(m, SphereSurface{}, o);
    CHECK(calls >= 5);
    CHECK(!r.time_budget_hit);
    CHECK(std::string(to_string(r.status)) == "ok");
    HexMesh m2 = sphere_mesh(0.2);
    o.progress.callback = [](void*, std::string_view, double f) { return f < 0.2; };
    CHECK_THROWS_AS(improve_quality(m2, SphereSurface{}, o), Cancelled);
}

TEST_CASE("the pipeline's smoothing settings (fit, max-min, patches) give bit-identical meshes on 1, 2 and 3 threads") {
    const TorusSurface torus;
    const HexMesh base = build_buffer_mesh(torus, 0.1, Point(-1.5, -1.5, -0.5), Point(1.5, 1.5, 0.5), 1);
    ImproveOptions o = SmoothStage{}.improve;  // the pipeline's own settings
    o.patch.threshold = 0.9;  // this small mesh ends the max-min sweep above 0.6: give the patches work
    o.patch.band = 0.2;
    std::vector<HexMesh> out;
    std::vector<ImproveReport> rep;
    for (int threads : {1, 2, 3}) {
        HexMesh m = base;
        o.threads = threads;
        rep.push_back(improve_quality(m, torus, o));
        out.push_back(std::move(m));
    }
    CHECK(rep[0].patch.ran);
    CHECK(rep[0].patch_report.patches > 0);
    CHECK(rep[0].after.inverted == 0);
    CHECK(rep[0].after.min > rep[0].before.min);
    for (std::size_t k = 1; k < out.size(); ++k) {
        CHECK(out[k].points == out[0].points);
        CHECK(out[k].hexes == out[0].hexes);
        CHECK(rep[k].after.min == rep[0].after.min);
        CHECK(rep[k].patch_report.patches == rep[0].patch_report.patches);
        CHECK(rep[k].patch_report.improved == rep[0].patch_report.improved);
        CHECK(rep[k].flow_report.moves == rep[0].flow_report.moves);
    }
}

TEST_CASE("VertexStar evaluates a vertex exactly as LocalContext does") {
    HexMesh m = grid_mesh(4, 4, 4, 0.5);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-0.15, 0.15);
    for (auto& p : m.points) p += Vec3(u(rng), u(rng), u(rng));
    detail::ensure_boundary(m);
    const detail::SmoothTopology t = detail::build_topology(m);
    const detail::LocalContext ctx{m, t};
    detail::VertexStar star;
    for (Index v = 0; v < m.num_points(); ++v) {
        star.gather(m, t, v);
        CHECK(star.edge_length() == ctx.edge_length(v));
        for (int trial = 0; trial < 3; ++trial) {
            const Point y = trial == 0 ? m.points[v] : Point(m.points[v] + Vec3(u(rng), u(rng), u(rng)));
            const detail::LocalEval a = star.eval_plain(y), b = ctx.eval_plain(v, y), c = ctx.eval(v, y, 40.0);
            CHECK(a.min == b.min);
            CHECK(a.mean == b.mean);
            CHECK(a.inverted == b.inverted);
            CHECK(a.min == c.min);
            CHECK(a.mean == c.mean);
            const detail::LocalEval d = star.eval_soft(y, 40.0, 0.8), e = ctx.eval(v, y, 40.0, 0.8);
            CHECK(d.min == e.min);
            CHECK(d.soft == e.soft);
            CHECK(d.mean == e.mean);
            CHECK(d.inverted == e.inverted);
        }
    }
}

TEST_CASE("VertexStar: deferred samples, per-hex minima and the early stop give the full evaluation's values") {
    HexMesh m = grid_mesh(4, 4, 4, 0.5);
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(-0.2, 0.2);
    for (auto& p : m.points) p += Vec3(u(rng), u(rng), u(rng));
    detail::ensure_boundary(m);
    const detail::SmoothTopology t = detail::build_topology(m);
    const detail::LocalContext ctx{m, t};
    detail::VertexStar lazy, full;
    int stopped = 0;
    for (Index v = 0; v < m.num_points(); ++v) {
        lazy.gather_points(m, t, v);
        full.gather(m, t, v);
        CHECK(lazy.edge_length() == full.edge_length());
        for (int trial = 0; trial < 3; ++trial) {
            const Point y = trial == 0 ? m.points[v] : Point(m.points[v] + Vec3(u(rng), u(rng), u(rng)));
            const detail::LocalEval a = lazy.eval_plain(y), b = ctx.eval_plain(v, y);
            CHECK(a.min == b.min);
            CHECK(a.mean == b.mean);
            CHECK(a.inverted == b.inverted);
            // Item::last is each hex's minimum with the vertex at y (the flow's per-hex cache takes it)
            std::size_t i = 0;
            for (Index k = t.v2h_offset[v]; k < t.v2h_offset[v + 1]; ++k, ++i) {
                std::array<Point, 8> P = m.corners(t.v2h[k]);
                for (int c = 0; c < 8; ++c)
                    if (m.hexes[t.v2h[k]][c] == v) P[c] = y;
                CHECK(lazy.items[i].last == detail::hex_min_quality(P));
            }
            // stop_below: a stop means some hex is below the bound (the position is rejected either way), no
            // stop gives the full values
            const double bound = b.min + 0.05 * (trial - 1);
            const detail::LocalEval c = full.eval_plain(y, bound);
            if (c.min < bound) {
                ++stopped;
                CHECK(b.min < bound);
            } else {
                CHECK(c.min == b.min);
                CHECK(c.mean == b.mean);
                CHECK(c.inverted == b.inverted);
            }
            const detail::LocalEval d = lazy.eval_soft(y, 40.0, 0.8), e = ctx.eval(v, y, 40.0, 0.8);
            CHECK(d.soft == e.soft);
        }
    }
    CHECK(stopped > 0);
}

TEST_CASE("max_surface_deviation is the largest per-vertex surface_deviation (batched and single queries)") {
    auto check = [](const auto& surface, HexMesh m) {
        detail::ensure_boundary(m);
        const detail::SmoothTopology t = detail::build_topology(m);
        const detail::LocalContext ctx{m, t};
        double brute = 0.0;
        for (Index v = 0; v < m.num_points(); ++v)
            if (t.on_boundary[v]) brute = std::max(brute, ctx.surface_deviation(surface, v, m.points[v]));
        CHECK(brute > 0.0);
        for (int threads : {1, 2}) CHECK(detail::max_surface_deviation(ctx, surface, threads) == brute);
    };
    const HexMesh sphere_mesh = build_buffer_mesh(SphereSurface{}, 0.25, Point(-1.1, -1.1, -1.1), Point(1.1, 1.1, 1.1), 1);
    check(SphereSurface{}, sphere_mesh);  // single queries
    const SurfaceIndex index(detail::icosphere(2000));  // batched closest points
    check(index, sphere_mesh);
}
