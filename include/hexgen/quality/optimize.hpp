// hexgen/quality/optimize.hpp
// Optimisation-based smoothing of the worst hexes: local vertex optimisation that maximises the minimum
// scaled Jacobian of the incident hexes, driven by a worklist.
//
//   template <class Surface>
//   OptimizeReport optimize_worst(HexMesh& mesh, const Surface& surface, const OptimizeOptions& = {});
//
// Input: a hex mesh (mesh.boundary computed when empty) and a surface projector (`closest_point(p).point`).
// Output: mesh.points changed in place. The minimum scaled Jacobian of the incident hexes of a vertex never
// decreases at a move, so no hex is ever inverted by this step.
// Worklist: the vertices of hexes with scaled Jacobian < threshold. Each pass visits them colour by colour;
// a vertex takes up to steps_per_visit ascent steps of the soft minimum (log-sum-exp, `temperature`) of the
// nine scaled-Jacobian samples of its hexes (numerical gradient, backtracking, accepted only when the true
// minimum rises, or stays and the soft minimum rises). Boundary vertices step in their tangent plane and are
// re-projected. The vertices of hexes still below threshold around a moved vertex form the next pass.
// Focus mode (focus_band > 0, a max-min sweep): every pass works on the vertices of the hexes below
// min(threshold, current mesh minimum + focus_band) only, so the effort goes to the worst hexes and the
// minimum rises pass after pass; it stops when a pass moves nothing, raises the minimum by less than
// min_gain for stall_passes passes in a row, or the pass budget is spent. A vertex that did not move is
// visited again only after a vertex of one of its hexes moved (no time spent on stuck vertices).
#pragma once
#include <algorithm>
#include <limits>
#include <type_traits>
#include <vector>

#include "detail/smooth_common.hpp"

HEXGEN_NAMESPACE_BEGIN

struct OptimizeOptions {
    double threshold = 0.65;          ///< hexes below this scaled Jacobian are optimised
    int max_passes = 8;               ///< worklist passes (iteration budget)
    int steps_per_visit = 4;          ///< ascent steps per vertex visit
    double temperature = 40.0;        ///< soft-min sharpness
    double mean_weight = 1.0;         ///< objective = soft minimum + mean_weight x mean SJ of the incident hexes
    double clip = 0.8;                ///< samples above this do not count (a vertex reaching it stops): keeps the
                                      ///< optimisation from trading good hexes' quality for the worst one's
    bool move_boundary = true;        ///< false: boundary vertices stay where they are
    double focus_band = 0.0;          ///< > 0: max-min sweep, each pass optimises the hexes below
                                      ///< min(threshold, mesh minimum + focus_band) (see the header comment)
    double min_gain = 1e-3;           ///< focus mode: a pass raising the minimum by less counts as a stall
    int stall_passes = 3;             ///< focus mode: stop after this many stalled passes in a row
    double max_deviation = std::numeric_limits<double>::infinity();  ///< boundary moves may not take the local
                                      ///< surface deviation (quad centres / edge midpoints to surface) above this
    int threads = 0;                  ///< worker threads (<= 0: all hardware threads); results do not depend on it
    double max_seconds = 60.0;        ///< safety-net time budget (<= 0: none)
    std::vector<std::uint8_t> locked; ///< per vertex, 1 = never move
    const CurveSlide* slide = nullptr; ///< locked vertices it lists slide along their curve (curve_slide.hpp). Default none.
};

struct OptimizeReport {
    Index initial_worklist = 0;    ///< vertices in the first pass
    Index vertices_moved = 0;      ///< distinct vertices moved
    Index visits = 0;              ///< vertex visits over all passes
    int passes = 0;                ///< passes run
    bool time_budget_hit = false;  ///< stopped by max_seconds
};

template <class Surface>
OptimizeReport optimize_worst(HexMesh& mesh, const Surface& surface, const OptimizeOptions& opt = {},
                              const detail::SmoothTopology* topology = nullptr) {
    OptimizeReport r;
    detail::ensure_boundary(mesh);
    std::optional<detail::SmoothTopology> own_topology;
    const detail::SmoothTopology& t = detail::use_topology(mesh, topology, own_topology);
    detail::LocalContext ctx{mesh, t};
    const detail::Deadline deadline = detail::Deadline::in_seconds(opt.max_seconds);
    constexpr bool has_surface = !std::is_same_v<Surface, detail::NoSurface>;
    std::vector<detail::VertexMode> mode = detail::vertex_modes(mesh, t, opt.locked, has_surface && opt.move_boundary, opt.slide);
    ctx.slide = opt.slide;
    detail::LocalOptParams lp;
    lp.temperature = opt.temperature;
    lp.max_steps = opt.steps_per_visit;
    lp.max_deviation = opt.max_deviation;
    lp.clip = std::max(opt.clip, opt.threshold);
    lp.mean_weight = opt.mean_weight;

    std::vector<double> q;
    detail::all_hex_quality(mesh, q, opt.threads);
    std::vector<Index> bad;
    double focus_min = std::numeric_limits<double>::infinity();
    int stalled = 0;
    if (opt.focus_band > 0) {
        for (double x : q) focus_min = std::min(focus_min, x);
        if (q.empty()) focus_min = 1.0;
    }
    const double first_below = opt.focus_band > 0 ? std::min(opt.threshold, focus_min + opt.focus_band) : opt.threshold;
    for (Index h = 0; h < mesh.num_hexes(); ++h)
        if (q[h] < first_below) bad.push_back(h);
    std::vector<std::uint8_t> mark, ever(mesh.points.size(), 0), hmark(mesh.hexes.size(), 0);
    auto movable = [&](std::vector<Index> vs) {
        std::vector<Index> keep;
        for (Index v : vs)
            if (mode[v] != detail::VertexMode::fixed) keep.push_back(v);
        return keep;
    };
    std::vector<Index> work = movable(detail::vertices_of_hexes(mesh, bad, mark));
    std::vector<std::uint8_t> stuck, touched;  // focus mode
    if (opt.focus_band > 0) {
        stuck.assign(mesh.points.size(), 0);
        touched.assign(mesh.hexes.size(), 0);
    }
    r.initial_worklist = static_cast<Index>(work.size());
    for (int pass = 0; pass < opt.max_passes && !work.empty(); ++pass) {
        if (deadline.passed()) {
            r.time_budget_hit = true;
            break;
        }
        std::vector<std::uint8_t> moved(mesh.points.size(), 0);
        std::vector<Point> start;
        if (opt.focus_band > 0) {
            start.resize(work.size());
            for (std::size_t i = 0; i < work.size(); ++i) start[i] = mesh.points[work[i]];
        }
        detail::color_pass(t, work, opt.threads, moved, [&](Index v) { return ctx.optimize_vertex(surface, v, mode[v], lp); });
        if (opt.focus_band > 0) {  // stuck: visited, did not move; touched: a hex with a vertex that moved
            std::fill(touched.begin(), touched.end(), 0);
            for (std::size_t i = 0; i < work.size(); ++i) {
                const Index v = work[i];
                const bool changed = mesh.points[v] != start[i];
                stuck[v] = !changed;
                if (changed)
                    for (Index k = t.v2h_offset[v]; k < t.v2h_offset[v + 1]; ++k) touched[t.v2h[k]] = 1;
            }
        }
        ++r.passes;
        r.visits += static_cast<Index>(work.size());
        // hexes around moved vertices: re-evaluate, keep those still below threshold
        std::vector<Index> hs;
        bool any_moved = false;
        for (Index v : work)
            if (moved[v] || opt.focus_band > 0) {  // focus mode: unreported small moves refresh q too
                ever[v] |= moved[v];
                any_moved |= moved[v] != 0;
                for (Index k = t.v2h_offset[v]; k < t.v2h_offset[v + 1]; ++k)
                    if (!hmark[t.v2h[k]]) {
                        hmark[t.v2h[k]] = 1;
                        hs.push_back(t.v2h[k]);
                    }
            }
        for (Index h : hs) hmark[h] = 0;
        parallel_for(hs.size(), opt.threads, [&](std::size_t i) { q[hs[i]] = detail::hex_min_quality(mesh.corners(hs[i])); }, 1024);
        std::vector<Index> still;
        if (opt.focus_band > 0) {
            if (!any_moved) break;
            double mn = std::numeric_limits<double>::infinity();
            for (double x : q) mn = std::min(mn, x);
            if (mn < focus_min + opt.min_gain) {
                if (++stalled >= opt.stall_passes) break;
            } else {
                stalled = 0;
            }
            focus_min = std::max(focus_min, mn);
            const double below = std::min(opt.threshold, mn + opt.focus_band);
            for (Index h = 0; h < mesh.num_hexes(); ++h)
                if (q[h] < below) still.push_back(h);
            // a stuck vertex is visited again only when one of its hexes changed in this pass
            std::vector<Index> cand = movable(detail::vertices_of_hexes(mesh, still, mark));
            work.clear();
            for (Index v : cand) {
                bool again = !stuck[v];
                for (Index k = t.v2h_offset[v]; k < t.v2h_offset[v + 1] && !again; ++k) again = touched[t.v2h[k]] != 0;
                if (again) work.push_back(v);
            }
            continue;
        } else {
            for (Index h : hs)
                if (q[h] < opt.threshold) still.push_back(h);
            std::sort(still.begin(), still.end());
        }
        work = movable(detail::vertices_of_hexes(mesh, still, mark));
    }
    for (std::uint8_t b : ever) r.vertices_moved += b;
    return r;
}

HEXGEN_NAMESPACE_END
