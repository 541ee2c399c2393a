// hexgen/quality/mean_ascent.hpp
// Mean ascent: per-vertex optimisation of the *mean* scaled Jacobian of the hexes around a vertex, for the
// hexes of middling quality that the max-min steps (optimize.hpp, patch_optimize.hpp) leave alone.
//
//   template <class Surface>
//   MeanAscentReport raise_mean(HexMesh& mesh, const Surface& surface, const MeanAscentOptions& = {});
//
// Why: the max-min steps only work on the band just above the mesh minimum, and their acceptance rule (the
// minimum of the incident hexes may not fall) blocks a move that lowers one good hex a little to raise its
// neighbours a lot. Measured on bunny.obj: 10,000 interior transition hexes stay between 0.3 and 0.6 after
// them (transition mean 0.656). Here each vertex of a hex below `threshold` takes up to `steps_per_visit`
// ascent steps of the mean, over its incident hexes, of each hex's soft minimum (log-sum-exp of its nine
// samples, `temperature`): numerical gradient (tangent plane and re-projection for boundary vertices),
// backtracking line search. A step is accepted only when
//   - the true mean of the incident hexes' scaled Jacobians rises,
//   - no incident hex inverts, and every incident hex stays at or above min(its value before, F), where
//     F = max(floor, mesh minimum on entry): hexes below F never get worse, so the mesh minimum never falls,
//   - a boundary vertex keeps the local surface deviation within max_deviation (or its value before).
// Passes visit the worklist colour by colour (deterministic on any thread count); the next pass takes the
// vertices of hexes still below threshold around vertices that moved. Stops after max_passes or when
// nothing moves.
// Input: a hex mesh (mesh.boundary computed when empty) and a surface projector (`closest_point(p).point`).
// Output: mesh.points changed in place.
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <type_traits>
#include <vector>

#include "detail/smooth_common.hpp"

HEXGEN_NAMESPACE_BEGIN

struct MeanAscentOptions {
    double threshold = 0.7;           ///< vertices of hexes below this are optimised
    double floor = 0.5;               ///< hexes may fall to max(floor, entry minimum), never lower (see above)
    double keep_clear_below = 0.3;    ///< vertices of hexes below this and their neighbours (one ring) do not
                                      ///< move: the re-projection, untangling and the pipeline's snap (which may
                                      ///< change hexes below 0.3) work there. Measured without it: the final
                                      ///< minimum moved on the CAD models (hook 0.075 -> 0.002, pinion 0.118 ->
                                      ///< 0.087, anchor 0.121 -> 0.116), where the snap raises the worst hexes
    int max_passes = 2;               ///< worklist passes (iteration budget)
    int steps_per_visit = 3;          ///< ascent steps per vertex visit
    double temperature = 30.0;        ///< per-hex soft-min sharpness (samples lie in [-1, 1]; clamped to 1..100)
    double initial_step = 0.15;       ///< first trial step, times the local edge length
    int line_search = 5;              ///< step halvings per ascent step
    double min_gain = 1e-4;           ///< a visit raising the local mean by less is not reported as a move
    double max_projection_jump = 0.5; ///< boundary vertex: reject when re-projection moves it more (x edge length)
    bool move_boundary = true;        ///< false: boundary vertices stay where they are
    bool hold_boundary_hexes = false; ///< true: the vertices of hexes with a boundary vertex stay too (the
                                      ///< pipeline's snap after the smoothing then sees the boundary hexes as
                                      ///< the max-min steps left them; measured without it: armadillo
                                      ///< Hausdorff 6.32% -> 6.99%)
    double max_deviation = std::numeric_limits<double>::infinity();  ///< boundary moves may not take the local
                                      ///< surface deviation (quad centres / edge midpoints to surface) above this
    int threads = 0;                  ///< worker threads (<= 0: all hardware threads); results do not depend on it
    double max_seconds = 0.0;         ///< safety-net time budget (<= 0: none)
    std::vector<std::uint8_t> locked; ///< per vertex, 1 = never move
    const CurveSlide* slide = nullptr; ///< locked vertices it lists slide along their curve (curve_slide.hpp). Default none.
};

struct MeanAscentReport {
    Index initial_worklist = 0;    ///< vertices in the first pass
    Index vertices_moved = 0;      ///< distinct vertices moved
    Index visits = 0;              ///< vertex visits over all passes
    int passes = 0;                ///< passes run
    double floor = 0.0;            ///< the floor F used (max(floor, entry minimum))
    bool time_budget_hit = false;  ///< stopped by max_seconds
};

namespace detail {

/// The hexes around one vertex (VertexStar) and, per hex, the sum of exp(-T q) over the four corner samples
/// that do not involve the vertex (fixed while it moves) and the hex's quality when the visit started.
struct MeanStar {
    VertexStar star;
    std::vector<double> fixed_exp;
    std::vector<double> start_q;
    void gather(const HexMesh& m, const SmoothTopology& t, Index v, double T, const std::vector<double>& q) {
        star.gather(m, t, v);
        fixed_exp.resize(star.items.size());
        start_q.resize(star.items.size());
        for (std::size_t i = 0; i < star.items.size(); ++i) {
            const VertexStar::Item& it = star.items[i];
            double s = 0.0;
            for (int c = 0; c < 8; ++c)
                if (!VertexStar::near(it.at, c)) s += std::exp(-T * it.corner[c]);
            fixed_exp[i] = s;
            start_q[i] = q[t.v2h[t.v2h_offset[v] + static_cast<Index>(i)]];
        }
    }
};

/// The star with the vertex at a trial point.
struct MeanStarEval {
    double soft_mean = 0.0;  ///< mean of the per-hex soft minima (-log(sum exp(-T q)) / T over the nine samples)
    double mean = 0.0;       ///< mean of the per-hex minima (scaled Jacobians)
    bool ok = true;          ///< (with check) no hex inverted and none below min(its start value, F)
    bool soft_done = true;   ///< soft_mean computed (false: the trial failed `need_mean_above`, soft_mean is 0)
};

/// With check, a trial that is not ok or whose mean is not above need_mean_above is returned before its soft
/// mean (the exponentials, most of the cost) is computed: soft_done false. The soft mean, when computed, takes
/// the samples in the same order either way (bit-identical).
inline MeanStarEval eval_mean_star(MeanStar& ms, const Point& x, double T, double F, bool check,
                                   double need_mean_above = -std::numeric_limits<double>::infinity()) {
    MeanStarEval r;
    double sum = 0.0;
    VertexStar& star = ms.star;
    for (std::size_t i = 0; i < star.items.size(); ++i) {
        VertexStar::Item& it = star.items[i];
        it.P[it.at] = x;
        // the five samples involving the vertex, kept in it.trial for the soft minimum below
        std::array<double, 9>& q = it.trial;
        q[0] = VertexStar::corner_sample(it.P, it.at);
        for (int k = 0; k < 3; ++k) q[1 + k] = VertexStar::corner_sample(it.P, hex_topology::corner_neighbors[it.at][k]);
        q[4] = VertexStar::centre_sample(it.P);
        double mn = it.fixed_min;
        for (int k = 0; k < 5; ++k) mn = std::min(mn, q[k]);
        sum += mn;
        if (check && (mn <= 0.0 || mn < std::min(ms.start_q[i], F))) r.ok = false;
    }
    const double n = static_cast<double>(std::max<std::size_t>(1, star.items.size()));
    r.mean = sum / n;
    if (check && (!r.ok || !(r.mean > need_mean_above))) {
        r.soft_done = false;
        return r;
    }
    double soft_sum = 0.0;
    for (std::size_t i = 0; i < star.items.size(); ++i) {
        // samples lie in [-1, 1], so exp(-T q) with T <= 100 neither overflows nor underflows to 0 for all nine
        double acc = ms.fixed_exp[i];
        for (int k = 0; k < 5; ++k) acc += std::exp(-T * star.items[i].trial[k]);
        soft_sum += -std::log(acc) / T;
    }
    r.soft_mean = soft_sum / n;
    return r;
}

}  // namespace detail

template <class Surface>
MeanAscentReport raise_mean(HexMesh& mesh, const Surface& surface, const MeanAscentOptions& opt = {},
                            const detail::SmoothTopology* topology = nullptr) {
    MeanAscentReport r;
    detail::ensure_boundary(mesh);
    if (mesh.hexes.empty()) return r;
    std::optional<detail::SmoothTopology> own_topology;
    const detail::SmoothTopology& t = detail::use_topology(mesh, topology, own_topology);
    detail::LocalContext ctx{mesh, t};
    const detail::Deadline deadline = detail::Deadline::in_seconds(opt.max_seconds);
    constexpr bool has_surface = !std::is_same_v<Surface, detail::NoSurface>;
    const std::vector<detail::VertexMode> mode = detail::vertex_modes(mesh, t, opt.locked, has_surface && opt.move_boundary, opt.slide);
    const bool bounded_dev = opt.max_deviation < std::numeric_limits<double>::infinity();

    std::vector<double> q;
    detail::all_hex_quality(mesh, q, opt.threads);
    double entry_min = std::numeric_limits<double>::infinity();
    for (double x : q) entry_min = std::min(entry_min, x);
    const double F = std::max(opt.floor, entry_min);
    r.floor = F;
    const double T = std::clamp(opt.temperature, 1.0, 100.0);

    // one vertex visit; returns true when the local mean rose by min_gain
    auto visit = [&](Index v) {
        const detail::VertexMode md = mode[v];
        if (md == detail::VertexMode::fixed) return false;
        thread_local detail::MeanStar star;
        star.gather(mesh, t, v, T, q);
        if (star.star.items.empty()) return false;
        const double L = star.star.edge_length();
        if (!(L > 0)) return false;
        const bool on_surface = md == detail::VertexMode::on_surface;
        double dev_bound = opt.max_deviation;
        if (on_surface && bounded_dev) dev_bound = std::max(dev_bound, ctx.surface_deviation(surface, v, mesh.points[v]));
        Vec3 n = Vec3::Zero();
        if (on_surface) {
            n = ctx.boundary_normal(v);
            if (n.squaredNorm() == 0) n = detail::surface_normal(surface, mesh.points[v]);
            if (n.squaredNorm() == 0) return false;
        }
        Point x = mesh.points[v];
        detail::MeanStarEval cur = detail::eval_mean_star(star, x, T, F, false);
        const double start_mean = cur.mean;
        const double h = 1e-4 * L;
        double step = opt.initial_step * L;
        bool moved = false;
        for (int it = 0; it < opt.steps_per_visit; ++it) {
            Vec3 g;
            for (int d = 0; d < 3; ++d) {
                Point a = x;
                a[d] += h;
                g[d] = (detail::eval_mean_star(star, a, T, F, false).soft_mean - cur.soft_mean) / h;
            }
            if (on_surface) g -= g.dot(n) * n;
            if (md == detail::VertexMode::on_curve) g = opt.slide->along(v, x, g);
            const double gl = g.norm();
            if (!(gl > 1e-12)) break;
            const Vec3 dir = g / gl;
            bool accepted = false;
            double a = step;
            for (int ls = 0; ls < opt.line_search && !accepted; ++ls, a *= 0.5) {
                Point y = x + a * dir;
                if (on_surface || md == detail::VertexMode::on_curve) {
                    const Point yp = on_surface ? detail::surface_point(surface, y) : opt.slide->project(v, y);
                    if ((yp - y).norm() > opt.max_projection_jump * L) continue;
                    y = yp;
                }
                const detail::MeanStarEval e = detail::eval_mean_star(star, y, T, F, true, cur.mean + 1e-12);
                if (!e.soft_done || !e.ok || !(e.mean > cur.mean + 1e-12)) continue;
                if (on_surface && bounded_dev && ctx.surface_deviation(surface, v, y) > dev_bound) continue;
                x = y;
                cur = e;
                accepted = true;
                step = std::min(2.0 * a, opt.initial_step * L);
            }
            if (!accepted) break;
            moved = true;
            if (on_surface) {
                mesh.points[v] = x;  // the boundary normal at the new position
                const Vec3 nn = ctx.boundary_normal(v);
                if (nn.squaredNorm() > 0) n = nn;
            }
        }
        if (!moved) return false;
        mesh.points[v] = x;
        return cur.mean > start_mean + opt.min_gain;
    };

    std::vector<Index> bad, poor;
    for (Index h = 0; h < mesh.num_hexes(); ++h) {
        if (q[h] < opt.threshold) bad.push_back(h);
        if (q[h] < opt.keep_clear_below) poor.push_back(h);
    }
    std::vector<std::uint8_t> mark, ever(mesh.points.size(), 0), hmark(mesh.hexes.size(), 0);
    std::vector<std::uint8_t> clear(mesh.points.size(), 0);  // 1: near a hex below keep_clear_below, held
    if (!poor.empty())
        for (Index v : detail::dilate(mesh, t, detail::vertices_of_hexes(mesh, poor, mark))) clear[v] = 1;
    if (opt.hold_boundary_hexes) {
        std::vector<Index> bv;
        for (Index v = 0; v < mesh.num_points(); ++v)
            if (t.on_boundary[v]) bv.push_back(v);
        for (Index v : detail::dilate(mesh, t, bv)) clear[v] = 1;
    }
    auto movable = [&](const std::vector<Index>& vs) {
        std::vector<Index> keep;
        for (Index v : vs)
            if (mode[v] != detail::VertexMode::fixed && !clear[v]) keep.push_back(v);
        return keep;
    };
    std::vector<Index> work = movable(detail::vertices_of_hexes(mesh, bad, mark));
    r.initial_worklist = static_cast<Index>(work.size());
    std::vector<Point> before;
    for (int pass = 0; pass < opt.max_passes && !work.empty(); ++pass) {
        if (deadline.passed()) {
            r.time_budget_hit = true;
            break;
        }
        before.resize(work.size());
        for (std::size_t i = 0; i < work.size(); ++i) before[i] = mesh.points[work[i]];
        std::vector<std::uint8_t> gained(mesh.points.size(), 0);
        // colour by colour: the vertices of one colour share no hex, and q of a colour's hexes is refreshed
        // before the next colour reads it (the floor test needs each hex's current value)
        std::vector<Index> order, off;
        detail::bucket_by_color(t, work, order, off);
        for (int c = 0; c < t.num_colors; ++c) {
            const std::size_t lo = off[c], hi = off[c + 1];
            if (lo == hi) continue;
            std::vector<Point> prev(hi - lo);
            for (std::size_t i = lo; i < hi; ++i) prev[i - lo] = mesh.points[order[i]];
            parallel_for_dynamic(hi - lo, opt.threads, [&](std::size_t i) {
                const Index v = order[lo + i];
                if (visit(v)) gained[v] = 1;
            }, 32);
            // refresh q of the hexes of the vertices that moved (serially collected, evaluated in parallel)
            std::vector<Index> hs;
            for (std::size_t i = lo; i < hi; ++i) {
                const Index v = order[i];
                if (mesh.points[v] == prev[i - lo]) continue;
                for (Index k = t.v2h_offset[v]; k < t.v2h_offset[v + 1]; ++k)
                    if (!hmark[t.v2h[k]]) {
                        hmark[t.v2h[k]] = 1;
                        hs.push_back(t.v2h[k]);
                    }
            }
            for (Index h : hs) hmark[h] = 0;
            parallel_for(hs.size(), opt.threads, [&](std::size_t i) { q[hs[i]] = detail::hex_min_quality(mesh.corners(hs[i])); }, 1024);
        }
        ++r.passes;
        r.visits += static_cast<Index>(work.size());
        // next pass: vertices of hexes still below threshold around vertices whose mean rose
        std::vector<Index> still;
        for (std::size_t i = 0; i < work.size(); ++i) {
            const Index v = work[i];
            ever[v] |= mesh.points[v] != before[i];
            if (!gained[v]) continue;
            for (Index k = t.v2h_offset[v]; k < t.v2h_offset[v + 1]; ++k) {
                const Index h = t.v2h[k];
                if (!hmark[h] && q[h] < opt.threshold) {
                    hmark[h] = 1;
                    still.push_back(h);
                }
            }
        }
        for (Index h : still) hmark[h] = 0;
        std::sort(still.begin(), still.end());
        work = movable(detail::vertices_of_hexes(mesh, still, mark));
    }
    for (std::uint8_t b : ever) r.vertices_moved += b;
    return r;
}

HEXGEN_NAMESPACE_END
