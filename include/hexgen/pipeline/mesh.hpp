// hexgen/pipeline/mesh.hpp
// The whole mesher: a closed triangle surface in, an adaptive conforming all-hex mesh out.
//
//   MeshResult mesh(const SurfaceMesh&, const MeshOptions& = {})      throws hexgen::Error on failure
//   MeshResult try_mesh(const SurfaceMesh&, const MeshOptions& = {})  never throws for a meshing failure:
//                                                                      result.report.ok / .message say why
// MeshResult { HexMesh mesh; MeshReport report; } (report.hpp). Stages, each timed in report.stages:
//   index    SurfaceIndex of the input (orientation repair, winding-number inside test), diagnostics
//   tree     Tree<CubeCell> or Tree<RhombicCell>: refine (min level, near-surface, error function), 2:1 balance
//   conform  hanging-node removal (2-refinement or 3-refinement policy): a conforming hex mesh
//   core     buffer-zone clearance (boundary/buffer_zone.hpp)
//   buffer   projection onto the surface and buffer layers (boundary/buffer_layer.hpp)
//   feature-lock  sharp features put on the mesh and locked for the smoothing, when MeshOptions::features
//   smooth   quality improvement (quality/improve.hpp), when MeshOptions::smoothing
//   snap     boundary vertices left off the surface are moved onto it where the hexes allow, input vertices
//            the boundary does not reach pull a boundary vertex, touching boundary sheets are separated
//   features sharp-feature chains, remaining moves and the report, when MeshOptions::features
//   interior-smooth  max-min and mean ascent of the interior vertices, the boundary final
//            (stages/interior_smooth_stage.hpp), when MeshOptions::smoothing
// MeshOptions::stop_after ends the run after tree, conform, core or final (all stages).
// Bad input: open, self-intersecting or inconsistently oriented surfaces are meshed where the winding
// number says "inside", with a warning in the report; a surface that encloses nothing or an exceeded cell
// budget is an error.
//
// The same pipeline from stage objects, for users who want control (each stage is a small object with
// name(), completes() and run(state, stage_report); the Pipeline runs them in order, times them, and stops
// at the first failure or after the stage that completes options.stop_after):
//
//   using namespace hexgen;
//   Pipeline<CubeCell, IndexStage, TreeStage, ConformStage<TwoRefinement>, CoreStage, BufferStage, SmoothStage,
//            SnapStage> p;
//   // or with stage settings: Pipeline<...> p{IndexStage{.self_intersections = false}, TreeStage{}, ...};
//   MeshResult r = p.run(surface, options);             // r.report.ok, r.report.stages[i].seconds ...
#pragma once
#include <cmath>
#include <optional>
#include <type_traits>

#include "../boundary/core_misses.hpp"
#include "../core/error.hpp"
#include "pipeline.hpp"
#include "stages/buffer_stage.hpp"
#include "stages/conform_stage.hpp"
#include "stages/core_stage.hpp"
#include "stages/feature_lock_stage.hpp"
#include "stages/feature_stage.hpp"
#include "stages/index_stage.hpp"
#include "stages/interior_smooth_stage.hpp"
#include "stages/smooth_stage.hpp"
#include "stages/snap_stage.hpp"
#include "stages/tree_stage.hpp"
#include "../conform/three_refinement.hpp"
#include "../conform/two_refinement.hpp"

HEXGEN_NAMESPACE_BEGIN

namespace detail {
template <class Policy, class Conform>
using DefaultPipeline = Pipeline<Policy, IndexStage, TreeStage, ConformStage<Conform>, CoreStage, BufferStage, FeatureLockStage,
                                 SmoothStage, SnapStage, FeatureStage, InteriorSmoothStage>;

inline bool core_topology_matches(const MeshReport& rep) {
    return rep.core_topology.components == rep.input_topology.components && rep.core_topology.euler == rep.input_topology.euler;
}

/// The default pipeline with the topology retry. The run stops after the core stage and checks the core's
/// boundary topology against a closed 2-manifold input's; when they differ (and `retry`), attempts build
/// other cores, reusing the surface index: when MeshOptions::topology_miss_reach > 0 (default off), first
/// the tree refined only around the input-surface samples the core missed (refine_points; one more level
/// per attempt, up to topology_levels, the misses of every earlier core together; skipped when the misses
/// exceed CoreMissOptions::max_points), then the whole surface band finer (thin_min_levels, one more level
/// per attempt, up to topology_levels). Every attempt's tree is bounded by topology_max_cells; a band
/// attempt over it, or predicted over it (3x the first tree's cells per level), ends the retry. The first
/// attempt whose core matches is meshed to the end and kept when it is valid and its final boundary matches
/// too; band attempts whose plain core differs are cleared again with the topology restoration
/// (MeshOptions::topology_restore); then a "restore" attempt clears the first level's tree with it, kept when it
/// matches or when its final mesh is valid and nearer the input's topology than the first core. Otherwise the
/// first run is meshed to the end from its core. At most 2 x topology_levels + 1 (<= 13) attempts; report.topology_attempts
/// lists them all (kind, levels, cells, core chi, final chi, time, outcome).
/// The paper's buffer-zone clearance (eps_s = 1/2 the largest cell at a vertex), the topology retry's first try.
inline constexpr double paper_clearance = 0.5;

template <class Policy, class Conform>
MeshResult run_checked(const SurfaceMesh& surface, const MeshOptions& options, bool retry) {
    using P = DefaultPipeline<Policy, Conform>;
    const P p;
    auto first = p.start(surface, options);
    const bool may_retry = retry && options.topology_levels > 0 &&
                           (options.stop_after == MeshStage::final || options.stop_after == MeshStage::core);
    if (!may_retry) return p.finish(std::move(first));
    p.advance(first, MeshStage::core);
    const MeshReport& r0 = first.report;
    const bool differs = r0.ok && r0.input_topology.closed && r0.input_topology.manifold && r0.core_topology.components > 0 &&
                         !core_topology_matches(r0);
    if (!differs) return p.finish(std::move(first));

    const auto t0 = first.started;
    const std::clock_t c0 = first.cpu_started;
    auto stage_of = [](const MeshReport& rep, const char* name) -> const StageReport* {
        for (const auto& st : rep.stages)
            if (st.name == name) return &st;
        return nullptr;
    };
    auto describe = [&](TopologyAttempt& a, const MeshReport& rep) {
        if (const StageReport* t = stage_of(rep, "tree")) a.cells = t->cells;
        a.core_components = rep.core_topology.components;
        a.core_euler = rep.core_topology.euler_total();
        a.core_matches = rep.ok && core_topology_matches(rep);
        a.restored = rep.core_restored;
    };
    // how far a boundary's topology is from the input's (components and total Euler characteristic)
    auto offset = [&](Index comps, std::int64_t chi) {
        return std::abs(static_cast<std::int64_t>(comps) - static_cast<std::int64_t>(r0.input_topology.components)) +
               std::abs(chi - r0.input_topology.euler_total());
    };
    std::vector<TopologyAttempt> attempts;
    {
        TopologyAttempt a;
        a.kind = "first";
        describe(a, r0);
        a.core_hexes = first.mesh.hexes.size();
        a.seconds = pipeline_seconds(t0);
        a.outcome = "core mismatch";
        attempts.push_back(a);
    }
    const int levels = std::clamp(options.topology_levels, 0, 6);
    const double h = r0.finest_size;
    // the misses of every core built so far (the first one's, then each local attempt's)
    std::vector<Point> misses;
    double miss_distance = 0;
    std::size_t misses_far = 0;  // samples beyond reach, before the cap
    bool misses_capped = false;  // more than CoreMissOptions::max_points: the core misses everywhere, not locally
    auto add_misses = [&](const HexMesh& core) {
        if (!(options.topology_miss_reach > 0) || !(h > 0)) return;
        CoreMissOptions mo;
        mo.reach = options.topology_miss_reach * h;
        mo.spacing = 0.5 * h;
        mo.threads = options.threads;
        CoreMisses m = find_core_misses(core, surface, mo);
        miss_distance = std::max(miss_distance, m.max_distance);
        misses_far += m.far;
        misses_capped = misses_capped || m.far > m.points.size();
        misses.insert(misses.end(), m.points.begin(), m.points.end());
    };
    add_misses(first.mesh);
    const std::string chi0 = std::to_string(r0.core_topology.euler_total()), chi_in = std::to_string(r0.input_topology.euler_total());
    // one attempt: to the core; when it matches (or, with `closer`, is nearer the input's than the first
    // core and restored), to the end; returns the kept result or nothing
    auto attempt = [&](MeshOptions o2, TopologyAttempt a, bool& over_budget, bool closer = false) -> std::optional<MeshResult> {
        const auto ta = std::chrono::steady_clock::now();
        o2.max_cells = std::min(options.max_cells, options.topology_max_cells);
        auto s = p.start(surface, o2);
        s.index = first.index;  // the same surface: its index and diagnostics are reused
        s.report.input = r0.input;
        s.report.input_topology = r0.input_topology;
        s.report.repairs = r0.repairs;
        p.advance(s, MeshStage::core);
        a.restore = o2.topology_restore;
        describe(a, s.report);
        const std::int64_t first_off = offset(r0.core_topology.components, r0.core_topology.euler_total());
        const bool nearer = closer && s.report.ok && s.report.core_restored &&
                            offset(s.report.core_topology.components, s.report.core_topology.euler_total()) < first_off;
        a.core_hexes = s.report.ok ? s.mesh.hexes.size() : 0;
        over_budget = false;
        std::optional<MeshResult> kept;
        if (!s.report.ok) {
            over_budget = s.report.message.find("cell budget") != std::string::npos;
            a.outcome = over_budget ? "over budget" : "failed: " + s.report.message;
        } else if (!a.core_matches && !nearer) {
            a.outcome = "core mismatch";
            if (a.kind == "local") add_misses(s.mesh);
        } else if (options.stop_after == MeshStage::core) {
            a.outcome = "kept";
            kept = p.finish(std::move(s));
        } else {
            MeshResult f = p.finish(std::move(s));
            a.meshed = true;
            a.final_euler = f.report.output_topology.euler_total();
            if (!f.report.ok) a.outcome = "failed: " + f.report.message;
            else if (f.report.mesh_invalid()) a.outcome = "final invalid";
            else if (!f.report.topology_matches &&
                     !(nearer && offset(f.report.output_topology.components, a.final_euler) < first_off))
                a.outcome = "final mismatch";
            else {
                if (!f.report.topology_matches) a.outcome = "kept (closer to the input than the first core)";
                else a.outcome = "kept";
                kept = std::move(f);
            }
        }
        a.seconds = pipeline_seconds(ta);
        attempts.push_back(a);
        return kept;
    };
    auto keep = [&](MeshResult f, const std::string& how) {
        f.report.topology_attempts = attempts;
        f.report.warnings.push_back("the core's boundary topology (chi " + chi0 + ") differed from the input's (chi " + chi_in +
                                    "): meshed again with " + how);
        f.report.seconds = pipeline_seconds(t0);
        f.report.cpu_seconds = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
        return f;
    };
    bool over = false;
    // a clearance below the paper's keeps more core next to the surface, which may bridge two sheets a cell
    // apart (measured on decimated-max.obj at 0.3: chi 0 against 2): the paper's clearance first, one core
    const bool own_clearance = std::is_same_v<Policy, CubeCell> && options.features.mode == MeshOptions::Features::Mode::none;
    const double clearance = options.clearance >= 0 ? options.clearance
                             : own_clearance        ? CoreStage{}.eps_octree
                                                    : BufferZoneOptions{}.eps_factor;
    if (clearance < paper_clearance) {
        MeshOptions o2 = options;
        o2.clearance = paper_clearance;
        TopologyAttempt a;
        a.kind = "clearance";
        if (auto f = attempt(o2, a, over)) return keep(std::move(*f), "the paper's buffer-zone clearance (0.5)");
    }
    if (misses_capped) {  // measured on cheese.off: 1e5+ samples missed, the local tree over the budget
        TopologyAttempt a;
        a.kind = "local";
        a.refine_points = misses_far;
        a.miss_distance = miss_distance;
        a.outcome = "skipped: the core misses the input in too many places (" + std::to_string(misses_far) + " samples)";
        attempts.push_back(a);
    }
    for (int k = 1; k <= levels && !misses.empty() && !misses_capped; ++k) {  // local attempts
        MeshOptions o2 = options;
        o2.refine_points = misses;
        o2.refine_levels = k;
        TopologyAttempt a;
        a.kind = "local";
        a.levels = k;
        a.refine_points = misses.size();
        a.miss_distance = miss_distance;
        if (auto f = attempt(o2, a, over)) {
            f->report.topology_local_levels = k;
            return keep(std::move(*f), "the tree " + std::to_string(k) + " level(s) finer around " +
                                           std::to_string(a.refine_points) + " surface points the core missed");
        }
    }
    for (int k = 1; k <= levels; ++k) {  // the whole band finer
        MeshOptions o2 = options;
        o2.thin_local = false;
        o2.thin_min_levels = r0.thin_extra_levels + k;
        o2.topology_restore = true;  // a band core that still differs is cleared again with the restoration
        TopologyAttempt a;
        a.kind = "band";
        a.levels = k;
        // the band's cells grow about 4x per level (measured 5.4x on hook, 5.9x on lever): a tree predicted
        // over the budget at 3x per level is not built (measured on cheese: 389,514 leaves, the budget 1e6)
        const double predicted = static_cast<double>(attempts.front().cells) * std::pow(3.0, k);
        if (predicted > static_cast<double>(std::min(options.max_cells, options.topology_max_cells))) {
            a.outcome = "over budget (predicted " + std::to_string(static_cast<long long>(predicted)) + " cells)";
            attempts.push_back(a);
            break;
        }
        if (auto f = attempt(o2, a, over)) {
            f->report.topology_extra_levels = k;
            return keep(std::move(*f), "the surface band " + std::to_string(k) + " level(s) finer");
        }
        if (over || attempts.back().outcome.rfind("failed", 0) == 0) break;  // finer is no option
    }
    // RD tree: the first level's tree with the octree's smaller clearance (CoreStage::eps_octree) and the
    // restoration, kept only when it matches (measured on lever.stl --tree rd: chi -10 as the input against -8,
    // min SJ 0.086 -> 0.092, Hausdorff 2.47% -> 1.83%; at 0.2 the RD minimum is lower on sphere, tetrahedron and
    // bunny, so it is not the RD default)
    if (std::is_same_v<Policy, RhombicCell> && options.clearance < 0 &&
        options.features.mode == MeshOptions::Features::Mode::none && CoreStage{}.eps_octree < clearance) {
        MeshOptions o2 = options;
        o2.clearance = CoreStage{}.eps_octree;
        o2.topology_restore = true;
        TopologyAttempt a;
        a.kind = "clearance";
        if (auto f = attempt(o2, a, over))
            return keep(std::move(*f), "the smaller buffer-zone clearance (" + detail::general_number(o2.clearance, 3) +
                                           ") and the topology restoration");
    }
    // the first level's tree again, its clearance with the topology restoration (bridges through the thin bars
    // and walls the plain clearance cut; measured on hook.stl: chi -26 -> -28 as the input); kept when it
    // matches, or when its final mesh is valid and nearer the input's topology than the first core
    if (!options.topology_restore) {
        MeshOptions o2 = options;
        o2.topology_restore = true;
        TopologyAttempt a;
        a.kind = "restore";
        if (auto f = attempt(o2, a, over, true))
            return keep(std::move(*f), "the clearance's topology restoration (bridges where the input has material)");
    }
    // no attempt matched: the first run goes on from its core
    MeshResult r = p.finish(std::move(first));
    attempts.front().outcome = "kept (no attempt matched)";
    attempts.front().meshed = true;
    attempts.front().final_euler = r.report.output_topology.euler_total();
    r.report.topology_attempts = attempts;
    return r;
}

template <class Policy>
MeshResult run_with_conform(const SurfaceMesh& surface, const MeshOptions& options, bool retry) {
    if (options.conform == ConformKind::two) return run_checked<Policy, TwoRefinement>(surface, options, retry);
    return run_checked<Policy, ThreeRefinement>(surface, options, retry);
}
}  // namespace detail

/// Runs the default pipeline; a meshing failure is reported in result.report (ok = false, message), not thrown.
/// When the thin-part sizing refined the band (report.thin_extra_levels > 0) and the result has inverted hexes
/// or failed, the surface is meshed again without it and the better result is returned (with a warning); with
/// the local mode (MeshOptions::thin_local) the uniform band is tried first.
/// With features locked for the smoothing (MeshOptions::features.lock) and an invalid result, each of those
/// runs is repeated with the lock off first (the better result is kept, with a warning).
/// When the core's boundary topology differs from a closed manifold input's, other cores are built right
/// after the core stage, first refined locally where the core missed the input, then with the whole band
/// finer (detail::run_checked; MeshOptions::topology_levels, topology_miss_reach, topology_max_cells;
/// report.topology_attempts).
inline MeshResult try_mesh(const SurfaceMesh& surface, const MeshOptions& options = {}) {
    if (options.buffer_layers != 1 && options.buffer_layers != 2) throw Error("mesh: buffer_layers must be 1 or 2");
    if (options.min_level < 0) throw Error("mesh: min_level must be >= 0");
    if (options.max_level > 20) throw Error("mesh: max_level must be <= 20");
    auto run_once = [&](const MeshOptions& o, bool retry) {
        if (o.tree == TreeKind::octree) return detail::run_with_conform<CubeCell>(surface, o, retry);
        return detail::run_with_conform<RhombicCell>(surface, o, retry);
    };
    auto is_bad = [&](const MeshResult& m) {
        return !m.report.ok || (options.stop_after == MeshStage::final && m.report.mesh_invalid());
    };
    auto describe_problem = [](const MeshReport& rep) {  // what went wrong with a bad result, for a warning
        return !rep.ok ? "a failure (" + rep.message + ")"
               : rep.quality.below_0 > 0 ? std::to_string(rep.quality.below_0) + " inverted hexes"
                                         : "an invalid mesh (" + rep.validity_problems + ")";
    };
    auto is_better = [](const MeshResult& a, const MeshResult& b) {  // a better than b
        return a.report.ok && (!b.report.ok || a.report.quality.below_0 < b.report.quality.below_0 ||
                               (a.report.valid && !b.report.valid));
    };
    // features fallback: when the features locked for the smoothing (FeatureLockStage) end in an invalid mesh
    // (measured on part: locked chains where the mesh cannot follow the curve fold the boundary onto itself in
    // the smoothing), mesh again with only the final feature stage, whose moves are guarded, and keep the better
    auto run = [&](const MeshOptions& o, bool retry) {
        MeshResult m = run_once(o, retry);
        if (o.features.mode == MeshOptions::Features::Mode::none || !o.features.lock || !o.smoothing || !is_bad(m)) return m;
        MeshOptions o2 = o;
        o2.features.lock = false;
        MeshResult m2 = run_once(o2, retry);
        if (!is_better(m2, m)) return m;
        m2.report.warnings.push_back(std::string("features locked for the smoothing gave ") +
                                     describe_problem(m.report) +
                                     ": meshed again with the features placed after the smoothing only");
        m2.report.seconds += m.report.seconds;
        return m2;
    };
    // the topology retry (detail::run_checked) runs inside the first run, right after its core stage
    MeshResult r = run(options, true);
    // thin-part fallback: when the finer band the thin parts asked for ends with inverted hexes (or fails),
    // mesh again without it (no topology retry) and keep that result if it is better (valid / fewer inverted hexes)
    // local thin-part fallback: the local mode (thin_local) refines the thin parts only, and where its level
    // changes cross the surface the buffer hexes may fold (measured: fertility --thin-local, 9 inverted); mesh
    // again with the uniform band and keep that result when it is better
    if (options.thin_parts && options.thin_local && is_bad(r)) {
        MeshOptions o2 = options;
        o2.thin_local = false;
        MeshResult r2 = run(o2, true);
        if (is_better(r2, r)) {
            r2.report.warnings.push_back("local thin-part refinement gave " + describe_problem(r.report) +
                                         ": meshed with the uniform thin-part band instead");
            r2.report.seconds += r.report.seconds;
            r = std::move(r2);
        }
    }
    const bool thin_used = r.report.finest_level > 0 && r.report.thin_extra_levels > 0;
    if (thin_used && is_bad(r)) {
        MeshOptions o2 = options;
        o2.thin_parts = false;
        MeshResult r2 = run(o2, false);
        if (is_better(r2, r)) {
            r2.report.warnings.push_back("thin-part sizing (" + std::to_string(r.report.thin_extra_levels) +
                                         " extra level(s)) gave " +
                                         describe_problem(r.report) +
                                         ": meshed without it (thin parts may be lost)");
            r2.report.thin_triangles = r.report.thin_triangles;
            r2.report.min_thickness = r.report.min_thickness;
            r2.report.seconds += r.report.seconds;
            return r2;
        }
    }
    return r;
}

/// Runs the default pipeline; throws hexgen::Error when a stage fails.
inline MeshResult mesh(const SurfaceMesh& surface, const MeshOptions& options = {}) {
    MeshResult r = try_mesh(surface, options);
    if (!r.report.ok) throw Error("meshing failed: " + r.report.message);
    return r;
}

HEXGEN_NAMESPACE_END
