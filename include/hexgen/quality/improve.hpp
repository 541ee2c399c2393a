// hexgen/quality/improve.hpp
// The quality-improvement stage: pillow (when needed) -> untangle -> surface fit (optional) -> geometric flow
// -> optimisation of the worst hexes -> max-min sweep (optional) -> joint patch optimisation (optional)
// -> polishing flow -> mean ascent (optional) -> re-project / untangle
// again if needed, with a report per step.
//
//   template <class Surface>
//   ImproveReport improve_quality(HexMesh& mesh, const Surface& surface, const ImproveOptions& options = {});
//
// Input: a conforming hex mesh whose boundary vertices lie on (or near) the surface, e.g. the core mesh plus
// buffer layer(s) after projection; mesh.boundary is computed when empty. `surface` is any projector with
// `closest_point(p)` returning an object with `.point` (and `.triangle`; `triangle_normal(t)` is used when
// present), e.g. hexgen::SurfaceIndex. Output: the mesh, improved in place (points; topology too when
// pillowing ran), and an ImproveReport.
// Guarantees: flow and optimisation never lower the minimum scaled Jacobian of the hexes around a moved
// vertex, so they never create an inverted hex. If inverted hexes remain at the end the report says so:
// report.inverted_remaining > 0 and report.status == ImproveStatus::inverted_remaining.
// Stopping is by iteration budgets (deterministic: same input and options give the same mesh on any thread
// count); max_seconds is only a safety net, and report.time_budget_hit says when it fired. When it is set,
// the flow may use at most 30% of the time left, the optimisation 40% (when the max-min sweep follows), the
// max-min sweep 80%, so a slow flow on a big mesh cannot starve the steps that raise the minimum.
// Sharp features: boundary vertices where the surface turns by more than feature_angle_deg (surface normals at
// the vertex and its boundary quads' centres when the projector has triangle_normal(), else the boundary quads'
// own normals) and the caller's `locked` vertices never move (with smooth_moves_sharp, the sharp-turn ones are
// held only by the untangling, the surface fit and the re-projection; the caller's always).
#pragma once
#include <chrono>
#include <ctime>
#include <limits>
#include <string_view>
#include <vector>

#include "../core/progress.hpp"
#include "boundary_pillow.hpp"
#include "geometric_flow.hpp"
#include "mean_ascent.hpp"
#include "optimize.hpp"
#include "patch_optimize.hpp"
#include "surface_fit.hpp"
#include "untangle.hpp"

HEXGEN_NAMESPACE_BEGIN

/// When to insert a boundary pillow layer.
enum class PillowMode : std::uint8_t {
    never,
    when_needed,  ///< default: only when some hex has two or more boundary faces
    always
};

struct ImproveOptions {
    bool fit_to_surface = false;                   ///< first put every boundary vertex on the surface and untangle
                                                   ///< (quality/surface_fit.hpp); default off, the pipeline turns it on
    SurfaceFitOptions fit{};                       ///< surface-fit budgets (threads/locked/time set from here)
    PillowMode pillow = PillowMode::when_needed;  ///< boundary pillowing policy
    PillowOptions pillow_options{};                ///< pillow depth
    UntangleOptions untangle{};                    ///< untangling budgets (threads/locked/time set from here)
    GeometricFlowOptions flow{};                   ///< geometric flow budgets
    OptimizeOptions optimize{};                    ///< worst-element optimisation budgets
    bool run_max_min = false;                      ///< after the optimisation, a focused max-min sweep (max_min)
    OptimizeOptions max_min = [] {                 ///< its budgets: hexes below 0.6, minimum only (mean weight 0),
        OptimizeOptions o;                         ///< worst band 0.1 above the current minimum, 40 passes
        o.threshold = 0.6;
        o.mean_weight = 0.0;
        o.focus_band = 0.1;
        o.steps_per_visit = 2;
        o.max_passes = 40;
        return o;
    }();
    bool run_patch = false;                        ///< after the max-min sweep, joint optimisation of the worst
                                                   ///< hexes' corners (patch_optimize.hpp); the pipeline turns it on
    PatchOptimizeOptions patch{};                  ///< its budgets
    bool run_star = false;                         ///< after the patch step, the same joint optimisation over the star of
                                                   ///< each worst hex's worst corner (PatchOptimizeOptions::star)
    PatchOptimizeOptions star = [] {               ///< its budgets (star on; the patch step's other defaults)
        PatchOptimizeOptions o;
        o.star = true;
        return o;
    }();
    bool patch_moves_sharp = false;                ///< the patch step may move sharp-turn vertices (caller's locks hold)
    bool smooth_moves_sharp = false;               ///< the flow and optimisation steps (flow, optimize, max-min, patch,
                                                   ///< polish) may move sharp-turn vertices too; the untangling, the
                                                   ///< surface fit and the final re-projection still hold them, and
                                                   ///< the caller's locks always hold. Default off, the pipeline turns it on
    bool run_flow = true;                          ///< run the geometric flow
    bool run_optimize = true;                      ///< run the optimisation of the worst hexes
    double quality_target = 0.5;                   ///< status is target_not_reached when min SJ ends below it
    double feature_angle_deg = 60.0;               ///< lock boundary vertices on sharper boundary turns (>= 180: off);
                                                   ///< vertices of hexes with SJ < 0.2 are not locked this way
    double max_deviation_growth = 0.05;            ///< flow/optimisation keep the boundary's distance to the surface
                                                   ///< (quad centres, edge midpoints) <= (1 + this) x its value on
                                                   ///< entry to the stage (< 0: no bound)
    int polish_iterations = 3;                     ///< geometric-flow sweeps after the optimisation (mean gain only)
    bool run_mean = false;                         ///< after the polish, mean ascent of the hexes below
                                                   ///< mean.threshold (mean_ascent.hpp); the pipeline turns it on
    MeanAscentOptions mean{};                      ///< its budgets
    std::vector<std::uint8_t> locked;              ///< per input vertex, 1 = never move
    const CurveSlide* slide = nullptr;             ///< locked vertices it lists slide along their curve in every
                                                   ///< pass (curve_slide.hpp; the fit and re-projection keep them). Default none.
    int threads = 0;                               ///< worker threads (<= 0: all hardware threads)
    double max_seconds = 120.0;                    ///< safety-net budget for the whole stage (<= 0: none)
    Progress progress{};                           ///< progress / cancellation callback
};

enum class ImproveStatus : std::uint8_t {
    ok,                  ///< no inverted hex and min SJ >= quality_target
    target_not_reached,  ///< no inverted hex, but min SJ < quality_target
    inverted_remaining   ///< FAILURE: the mesh still has inverted (or degenerate) hexes
};

inline const char* to_string(ImproveStatus s) {
    switch (s) {
        case ImproveStatus::ok: return "ok";
        case ImproveStatus::target_not_reached: return "target_not_reached";
        case ImproveStatus::inverted_remaining: return "inverted_remaining";
    }
    return "?";
}

/// Quality after one step and how long it took.
struct ImproveStep {
    QualityStats quality{};  ///< after the step
    double seconds = 0.0;    ///< wall time of the step
    double cpu_seconds = 0.0;  ///< CPU time of the step, all threads of the process (std::clock)
    bool ran = false;        ///< false when the step was skipped
};

struct ImproveReport {
    ImproveStatus status = ImproveStatus::ok;
    QualityStats before{};        ///< on entry
    ImproveStep fit{}, pillow{}, untangle{}, flow{}, optimize{}, max_min{}, patch{}, star{}, polish{}, mean{}, final_repair{};
    SurfaceFitReport fit_report{};
    QualityStats after{};         ///< on exit
    PillowReport pillow_report{};
    UntangleReport untangle_report{};
    GeometricFlowReport flow_report{};
    GeometricFlowReport polish_report{};
    double deviation_before = 0.0;   ///< max distance of boundary samples to the surface before the flow (after the fit)
    double deviation_after = 0.0;    ///< ... on exit
    OptimizeReport optimize_report{};
    OptimizeReport max_min_report{};
    PatchOptimizeReport patch_report{};
    PatchOptimizeReport star_report{};
    MeanAscentReport mean_report{};
    UntangleReport repair_report{};  ///< second untangle after optimisation (only if needed)
    Index hexes_pillowed = 0;        ///< hexes added by pillowing
    Index hexes_untangled = 0;       ///< inverted hexes fixed (all untangle runs)
    Index vertices_moved = 0;        ///< input vertices whose position changed (pillow copies not counted)
    Index locked_vertices = 0;       ///< vertices held fixed (caller's + sharp boundary)
    Index off_surface_vertices = 0;  ///< boundary vertices left off the surface at the end
    Index inverted_remaining = 0;    ///< inverted or degenerate hexes at the end: > 0 means FAILURE
    bool time_budget_hit = false;    ///< a step stopped on the time safety net
    double seconds = 0.0;            ///< total wall time
    double cpu_seconds = 0.0;        ///< total CPU time, all threads of the process (std::clock)
};

template <class Surface>
ImproveReport improve_quality(HexMesh& mesh, const Surface& surface, const ImproveOptions& opt = {}) {
    using clock = std::chrono::steady_clock;
    const auto t_start = clock::now();
    auto since = [](clock::time_point a) { return std::chrono::duration<double>(clock::now() - a).count(); };
    auto cpu_now = [] { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; };
    const double cpu_start = cpu_now();
    auto left = [&]() {
        if (opt.max_seconds <= 0) return 0.0;
        return std::max(1e-3, opt.max_seconds - since(t_start));
    };
    ImproveReport r;
    detail::ensure_boundary(mesh);
    r.before = detail::stats_of(mesh, opt.threads);
    std::vector<Point> original = mesh.points;  // to count moved vertices
    const Index n_in = mesh.num_points();
    opt.progress.report("improve", 0.0);

    // locked vertices: caller's + sharp boundary turns of the input
    auto caller_locks = [&] {  // the caller's locks over the mesh's current vertices (0/1)
        std::vector<std::uint8_t> l(mesh.points.size(), 0);
        for (std::size_t i = 0; i < std::min(l.size(), opt.locked.size()); ++i) l[i] = opt.locked[i] ? 1 : 0;
        return l;
    };
    std::vector<std::uint8_t> locked = caller_locks();
    // one topology for all the steps (rebuilt only when the pillowing changes the hexes)
    detail::SmoothTopology topo = detail::build_topology(mesh);
    {
        std::vector<double> q;
        detail::all_hex_quality(mesh, q, opt.threads);
        const auto sharp = detail::sharp_boundary_vertices_on(mesh, topo, surface, opt.feature_angle_deg, q, opt.threads);
        for (std::size_t i = 0; i < locked.size(); ++i) locked[i] |= sharp[i];
    }

    // 1. pillow
    {
        const auto t0 = clock::now();
        const double c0 = cpu_now();
        const bool need = opt.pillow == PillowMode::always ||
                          (opt.pillow == PillowMode::when_needed && count_multi_boundary_hexes(mesh) > 0);
        if (need) {
            PillowOptions po = opt.pillow_options;
            po.threads = opt.threads;
            r.pillow_report = pillow_boundary(mesh, po);
            r.hexes_pillowed = r.pillow_report.hexes_added;
            locked.resize(mesh.points.size(), 0);  // inner copies are free
            detail::ensure_boundary(mesh);
            topo = detail::build_topology(mesh);
            r.pillow.ran = true;
            r.pillow.quality = detail::stats_of(mesh, opt.threads);
        } else {
            r.pillow.quality = r.before;
        }
        r.pillow.seconds = since(t0);
        r.pillow.cpu_seconds = cpu_now() - c0;
    }
    for (std::uint8_t b : locked) r.locked_vertices += b;
    opt.progress.report("improve", 0.1);

    // 2. untangle
    {
        const auto t0 = clock::now();
        const double c0 = cpu_now();
        UntangleOptions uo = opt.untangle;
        uo.threads = opt.threads;
        uo.locked = locked;
        uo.slide = opt.slide;
        uo.max_seconds = left();
        r.untangle_report = untangle(mesh, surface, uo, &topo);
        r.untangle.ran = r.untangle_report.inverted_before > 0;
        r.untangle.quality = detail::stats_of(mesh, opt.threads);
        r.untangle.seconds = since(t0);
        r.untangle.cpu_seconds = cpu_now() - c0;
        r.time_budget_hit |= r.untangle_report.time_budget_hit;
    }
    opt.progress.report("improve", 0.3);

    // 2b. surface fit: boundary vertices onto the surface (then untangled on it; undone where that fails)
    if (opt.fit_to_surface) {
        const auto t0 = clock::now();
        const double c0 = cpu_now();
        SurfaceFitOptions fo = opt.fit;
        fo.threads = opt.threads;
        fo.locked = locked;
        if (opt.max_seconds > 0) fo.max_seconds = std::min(fo.max_seconds > 0 ? fo.max_seconds : left(), 0.25 * left());
        r.fit_report = fit_boundary_to_surface(mesh, surface, fo, &topo);
        r.fit.ran = true;
        r.fit.quality = detail::stats_of(mesh, opt.threads);
        r.fit.seconds = since(t0);
        r.fit.cpu_seconds = cpu_now() - c0;
        r.time_budget_hit |= r.fit_report.time_budget_hit;
    } else {
        r.fit.quality = r.untangle.quality;
    }

    double dev_limit = std::numeric_limits<double>::infinity();
    {
        detail::LocalContext ctx{mesh, topo};
        r.deviation_before = detail::max_surface_deviation(ctx, surface, opt.threads);
        if (opt.max_deviation_growth >= 0)
            dev_limit = std::max(r.deviation_before * (1.0 + opt.max_deviation_growth), 1e-9 * mesh.bounding_box().diagonal());
    }

    // One smoothing step with the shared settings (threads, locked vertices, deviation limit, `share` of the
    // time left when a budget is set); records the step's quality, time and budget flag.
    auto run_step = [&](ImproveStep& step, auto o, double share, auto&& call) {
        const auto t0 = clock::now();
        const double c0 = cpu_now();
        o.threads = opt.threads;
        o.locked = opt.smooth_moves_sharp ? caller_locks() : locked;
        o.slide = opt.slide;
        o.max_seconds = opt.max_seconds > 0 ? share * left() : 0.0;
        o.max_deviation = dev_limit;
        auto rep = call(o);
        step.ran = true;
        step.quality = detail::stats_of(mesh, opt.threads);
        step.seconds = since(t0);
        step.cpu_seconds = cpu_now() - c0;
        r.time_budget_hit |= rep.time_budget_hit;
        return rep;
    };
    auto flow = [&](const GeometricFlowOptions& o) { return geometric_flow(mesh, surface, o, &topo); };
    auto optimize = [&](const OptimizeOptions& o) { return optimize_worst(mesh, surface, o, &topo); };

    // 3. geometric flow (keeps time for the optimisation steps)
    if (opt.run_flow)
        r.flow_report = run_step(r.flow, opt.flow, 0.3, flow);
    else
        r.flow.quality = r.fit.quality;
    opt.progress.report("improve", 0.5);

    // 4. optimisation of the worst hexes
    if (opt.run_optimize)
        r.optimize_report = run_step(r.optimize, opt.optimize, opt.run_max_min ? 0.4 : 1.0, optimize);
    else
        r.optimize.quality = r.flow.quality;
    // 4a. max-min sweep: the worst band only, minimum objective (the polish keeps a little time)
    if (opt.run_max_min)
        r.max_min_report = run_step(r.max_min, opt.max_min, 0.8, optimize);
    else
        r.max_min.quality = r.optimize.quality;
    // 4b. joint optimisation of the worst hexes' corners (where one vertex at a time is stuck)
    if (opt.run_patch)
        r.patch_report = run_step(r.patch, opt.patch, 0.8, [&](PatchOptimizeOptions o) {
            if (opt.patch_moves_sharp) o.locked = caller_locks();  // only the caller's locks hold (sharp-turn vertices may slide)
            return optimize_patches(mesh, surface, o, &topo);
        });
    else
        r.patch.quality = r.max_min.quality;
    // 4b'. the same over the star of each worst hex's worst corner (its neighbours move with it)
    if (opt.run_star)
        r.star_report = run_step(r.star, opt.star, 0.8, [&](PatchOptimizeOptions o) {
            if (opt.patch_moves_sharp) o.locked = caller_locks();
            return optimize_patches(mesh, surface, o, &topo);
        });
    else
        r.star.quality = r.patch.quality;
    // 4c. polish: a few flow sweeps that only raise the mean (never the minimum down)
    if (opt.run_flow && opt.polish_iterations > 0) {
        GeometricFlowOptions fo = opt.flow;
        fo.iterations = opt.polish_iterations;
        fo.require_mean_gain = true;
        r.polish_report = run_step(r.polish, fo, 1.0, flow);
    } else {
        r.polish.quality = r.star.quality;
    }
    // 4d. mean ascent of the middling hexes (hexes may fall to max(mean.floor, the minimum so far), no lower)
    if (opt.run_mean)
        r.mean_report = run_step(r.mean, opt.mean, 1.0, [&](const MeanAscentOptions& o) { return raise_mean(mesh, surface, o, &topo); });
    else
        r.mean.quality = r.polish.quality;
    opt.progress.report("improve", 0.9);

    // 5. repair: vertices left off the surface go back where possible, then untangle what is still inverted
    {
        const auto t0 = clock::now();
        const double c0 = cpu_now();
        // floor: the re-projection may not take a hex below the minimum reached so far (nor below 0.2)
        const double floor = std::max(0.2, r.mean.quality.min);
        r.off_surface_vertices = reproject_boundary(mesh, surface, opt.threads, locked, floor, &topo);
        const QualityStats s = detail::stats_of(mesh, opt.threads);
        if (s.inverted > 0) {
            UntangleOptions uo = opt.untangle;
            uo.threads = opt.threads;
            uo.locked = locked;
            uo.slide = opt.slide;
            uo.max_seconds = left();
            r.repair_report = untangle(mesh, surface, uo, &topo);
            r.time_budget_hit |= r.repair_report.time_budget_hit;
            r.final_repair.ran = true;
            r.off_surface_vertices = reproject_boundary(mesh, surface, opt.threads, locked, 0.2, &topo);
        }
        r.final_repair.quality = detail::stats_of(mesh, opt.threads);
        r.final_repair.seconds = since(t0);
        r.final_repair.cpu_seconds = cpu_now() - c0;
    }
    r.after = r.final_repair.quality;
    {
        detail::LocalContext ctx{mesh, topo};
        r.deviation_after = detail::max_surface_deviation(ctx, surface, opt.threads);
    }
    r.hexes_untangled = r.untangle_report.hexes_untangled + r.repair_report.hexes_untangled;
    for (Index v = 0; v < n_in; ++v)
        if (mesh.points[v] != original[v]) ++r.vertices_moved;
    r.inverted_remaining = r.after.inverted;
    r.status = r.inverted_remaining > 0              ? ImproveStatus::inverted_remaining
               : r.after.min < opt.quality_target    ? ImproveStatus::target_not_reached
                                                     : ImproveStatus::ok;
    r.seconds = since(t_start);
    r.cpu_seconds = cpu_now() - cpu_start;
    opt.progress.report("improve", 1.0);
    return r;
}

HEXGEN_NAMESPACE_END
