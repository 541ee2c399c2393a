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
#include "../core/error.hpp"
#include "pipeline.hpp"
#include "stages/buffer_stage.hpp"
#include "stages/conform_stage.hpp"
#include "stages/core_stage.hpp"
#include "stages/feature_lock_stage.hpp"
#include "stages/feature_stage.hpp"
#include "stages/index_stage.hpp"
#include "stages/smooth_stage.hpp"
#include "stages/snap_stage.hpp"
#include "stages/tree_stage.hpp"
#include "../conform/three_refinement.hpp"
#include "../conform/two_refinement.hpp"

HEXGEN_NAMESPACE_BEGIN

namespace detail {
template <class Policy, class Conform>
MeshResult run_default_pipeline(const SurfaceMesh& surface, const MeshOptions& options) {
    Pipeline<Policy, IndexStage, TreeStage, ConformStage<Conform>, CoreStage, BufferStage, FeatureLockStage, SmoothStage, SnapStage,
             FeatureStage> p;
    return p.run(surface, options);
}
template <class Policy>
MeshResult run_with_conform(const SurfaceMesh& surface, const MeshOptions& options) {
    if (options.conform == ConformKind::two) {
        return run_default_pipeline<Policy, TwoRefinement>(surface, options);
    }
    return run_default_pipeline<Policy, ThreeRefinement>(surface, options);
}
}  // namespace detail

/// Runs the default pipeline; a meshing failure is reported in result.report (ok = false, message), not thrown.
/// When the thin-part sizing refined the band (report.thin_extra_levels > 0) and the result has inverted hexes
/// or failed, the surface is meshed again without it and the better result is returned (with a warning).
/// With features locked for the smoothing (MeshOptions::features.lock) and an invalid result, each of those
/// runs is repeated with the lock off first (the better result is kept, with a warning).
/// When the core's boundary topology differs from a closed manifold input's, the core is built again with a
/// finer surface band (MeshOptions::topology_levels, topology_max_cells) and, when it then matches, that
/// band is meshed to the end (with a warning; report.topology_extra_levels).
inline MeshResult try_mesh(const SurfaceMesh& surface, const MeshOptions& options = {}) {
    if (options.buffer_layers != 1 && options.buffer_layers != 2) throw Error("mesh: buffer_layers must be 1 or 2");
    if (options.min_level < 0) throw Error("mesh: min_level must be >= 0");
    if (options.max_level > 20) throw Error("mesh: max_level must be <= 20");
    auto run_once = [&](const MeshOptions& o) {
        if (o.tree == TreeKind::octree) return detail::run_with_conform<CubeCell>(surface, o);
        return detail::run_with_conform<RhombicCell>(surface, o);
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
    auto run = [&](const MeshOptions& o) {
        MeshResult m = run_once(o);
        if (o.features.mode == MeshOptions::Features::Mode::none || !o.features.lock || !o.smoothing || !is_bad(m)) return m;
        MeshOptions o2 = o;
        o2.features.lock = false;
        MeshResult m2 = run_once(o2);
        if (!is_better(m2, m)) return m;
        m2.report.warnings.push_back(std::string("features locked for the smoothing gave ") +
                                     describe_problem(m.report) +
                                     ": meshed again with the features placed after the smoothing only");
        m2.report.seconds += m.report.seconds;
        return m2;
    };
    MeshResult r = run(options);
    // thin-part fallback: when the finer band the thin parts asked for ends with inverted hexes (or fails),
    // mesh again without it and keep that result if it is better (valid / fewer inverted hexes)
    const bool thin_used = r.report.finest_level > 0 && r.report.thin_extra_levels > 0;
    if (thin_used && is_bad(r)) {
        MeshOptions o2 = options;
        o2.thin_parts = false;
        MeshResult r2 = run(o2);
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
    // topology retry: the core (before any projection) has another boundary topology than a closed manifold
    // input: build the core again with the whole band finer, and mesh to the end with the first level whose
    // core matches (a retry whose tree exceeds topology_max_cells, or whose final mesh is invalid or no longer
    // matches, is given up and the first result kept)
    const auto core_matches = [&](const MeshReport& rep) {
        return rep.core_topology.components == rep.input_topology.components && rep.core_topology.euler == rep.input_topology.euler;
    };
    const bool retry = options.topology_levels > 0 && r.report.ok && r.report.input_topology.closed &&
                       r.report.input_topology.manifold && r.report.core_topology.components > 0 &&
                       !core_matches(r.report) &&
                       (options.stop_after == MeshStage::final || options.stop_after == MeshStage::core);
    if (retry) {
        double spent = r.report.seconds;
        for (int k = 1; k <= std::min(options.topology_levels, 6); ++k) {
            MeshOptions o2 = options;
            o2.thin_local = false;
            o2.thin_min_levels = r.report.thin_extra_levels + k;
            o2.max_cells = std::min(options.max_cells, options.topology_max_cells);
            o2.stop_after = MeshStage::core;
            MeshResult c = run_once(o2);
            spent += c.report.seconds;
            if (!c.report.ok) break;  // over the budget (or failed): finer is no option
            if (!core_matches(c.report)) continue;
            o2.stop_after = options.stop_after;
            MeshResult f = options.stop_after == MeshStage::core ? std::move(c) : run(o2);
            if (options.stop_after == MeshStage::final) spent += f.report.seconds;
            if (is_bad(f) || (options.stop_after == MeshStage::final && !f.report.topology_matches)) break;
            f.report.topology_extra_levels = k;
            f.report.warnings.push_back("the core's boundary topology (chi " + std::to_string(r.report.core_topology.euler_total()) +
                                        ") differed from the input's (chi " + std::to_string(r.report.input_topology.euler_total()) +
                                        "): meshed again with the surface band " + std::to_string(k) + " level(s) finer");
            f.report.seconds = spent;
            return f;
        }
        r.report.seconds = spent;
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
