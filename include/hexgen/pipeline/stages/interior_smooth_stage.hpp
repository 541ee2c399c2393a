// hexgen/pipeline/stages/interior_smooth_stage.hpp
// InteriorSmoothStage: the last stage. Once the boundary is final (after the smoothing, the snap and the feature
// stage), the interior vertices are smoothed again with the boundary fixed: a max-min sweep of the worst hexes
// (quality/optimize.hpp), then the mean ascent of the middling ones (quality/mean_ascent.hpp).
//
// Why a stage of its own: inside the smoothing the mean ascent holds the vertices of the hexes at the boundary
// (MeanAscentOptions::hold_boundary_hexes) and near the worst hexes (keep_clear_below), because the snap stage that
// follows works on those hexes (measured then: armadillo Hausdorff 6.32% -> 6.99% without the hold), and the snap
// may take hexes down to its floor (0.3) after the max-min steps ran. Here nothing follows, so the inner vertices of
// the buffer layer and the core vertices next to it may move: the core hexes there carry most of the mean's gain,
// and the worst hexes the snap left get the max-min sweep again. The boundary is not touched, so the Hausdorff
// distance and the boundary topology are exactly those of the snap / feature stages; the max-min sweep never
// lowers the minimum of the hexes around a moved vertex, the mean ascent takes no hex below max(floor, the mesh
// minimum) nor one under that below its own value, so the mesh minimum never falls and no hex inverts;
// deterministic on any thread count (colour passes). Skipped when MeshOptions::smoothing is off or the mesh has
// inverted hexes. Measured: see the budgets below and the README sweep.
#pragma once
#include <ctime>
#include <string>
#include <vector>

#include "../../quality/mean_ascent.hpp"
#include "../../quality/optimize.hpp"
#include "../../quality/shape_smooth.hpp"
#include "../../tree/rhombic_cell.hpp"
#include "../pipeline_state.hpp"

HEXGEN_NAMESPACE_BEGIN

struct InteriorSmoothStage {
    /// Run the stage (default on).
    bool enabled = true;
    /// The max-min sweep: hexes below 0.5 (the smooth models' target), minimum only, the band 0.1 above the
    /// current minimum, at most 40 passes (stops on stall), boundary fixed (the smoothing's max_min settings
    /// otherwise). Measured on the final meshes before this stage: bunny 0.301 -> 0.321 (the snap's 0.3 floor at
    /// the ears), lever 0.354 -> 0.420, cheese 0.256 -> 0.272, decimated-max 0.298 -> 0.299, armadillo 0.321 ->
    /// 0.322 (their worst corners are boundary corners of buffer hexes: two of the three edges there are boundary
    /// edges, which stay). With the smoothing's 0.6 the sweep also worked on models already above 0.5 and cost
    /// mean: sphere 0.862 -> 0.847 for a minimum 0.515 -> 0.530 (0.871 after the mean ascent against 0.875).
    OptimizeOptions max_min = [] {
        OptimizeOptions o;
        o.threshold = 0.5;
        o.mean_weight = 0.0;
        o.focus_band = 0.1;
        o.steps_per_visit = 2;
        o.max_passes = 40;
        o.move_boundary = false;
        o.max_seconds = 0;
        return o;
    }();
    /// The mean ascent: the interior vertices of hexes below 0.9, 2 passes of 2 ascent steps, hexes may fall to 0.5
    /// or the mesh minimum (the larger), no hold near the worst hexes or at the boundary. Measured on the final
    /// bunny mesh (94,051 hexes): mean 0.8695 -> 0.8786 (core hexes 0.952 -> 0.964, buffer 0.796 -> 0.799,
    /// transition 0.695 -> 0.701), minimum unchanged; threshold 0.95: 0.8789 at 10% more time; 10 passes with no
    /// floor: 0.8848 at 3x the time (transition hexes reach only 0.72: see the README on the template's cap);
    /// moving the boundary vertices along the surface as well: +0.002 more.
    MeanAscentOptions mean = [] {
        MeanAscentOptions o;
        o.threshold = 0.9;
        o.floor = 0.5;
        o.keep_clear_below = 0.0;
        o.max_passes = 2;
        o.steps_per_visit = 2;
        o.move_boundary = false;
        o.hold_boundary_hexes = false;
        return o;
    }();
    static const char* name() { return "interior-smooth"; }
    static MeshStage completes() { return MeshStage::final; }
    static bool is_prefix() { return false; }

    /// The max-min sweep is kept only when it raises the mesh minimum by this much; otherwise its moves are
    /// undone (they cost mean for nothing: measured on igea, minimum 0.460 unchanged, mean 0.860 -> 0.858).
    double max_min_gain = 1e-3;
    /// RD tree only: before the two steps, the global shape smoothing of the interior vertices
    /// (quality/shape_smooth.hpp: conjugate gradients on the inverse mean ratio of every corner, `shape`). The RD
    /// core is made of affine copies of the rhombohedron (0.7698 at every corner), where the local smoothers stall;
    /// the descent may lower the minimum, so the result (shape smoothing, max-min sweep, mean ascent) is kept only
    /// when the mesh minimum did not fall and the mean rose; otherwise the points are put back and the two steps run
    /// alone. Measured (`--tree rd`, final meshes, min / mean SJ): sphere 0.359 / 0.734 -> 0.439 / 0.817, bunny
    /// 0.216 / 0.696 -> 0.216 / 0.759 (300 iterations; README "RD tree" for the sweep). The octree path never runs it.
    bool shape_rd = true;
    ShapeSmoothOptions shape{};  ///< threads are taken from MeshOptions
    struct Result {
        OptimizeReport max_min;
        bool max_min_kept = false;  ///< the sweep raised the minimum by max_min_gain and was kept
        MeanAscentReport mean;
        ShapeSmoothReport shape;    ///< the shape smoothing, when it ran (apply_shaped)
        bool shape_kept = false;    ///< ... and its result was kept
    };
    /// Both steps on a mesh (its boundary quads computed when empty): interior vertices only, `locked` ones held.
    Result apply(HexMesh& mesh, int threads, const std::vector<std::uint8_t>& locked = {}) const {
        detail::ensure_boundary(mesh);
        const detail::SmoothTopology topo = detail::build_topology(mesh);
        const detail::NoSurface fixed;  // no projector: boundary vertices stay (and move_boundary is forced off)
        Result r;
        OptimizeOptions mo = max_min;
        mo.move_boundary = false;
        mo.threads = threads;
        mo.locked = locked;
        {
            const std::vector<Point> saved = mesh.points;
            const double min_before = detail::stats_of(mesh, threads).min;
            r.max_min = optimize_worst(mesh, fixed, mo, &topo);
            r.max_min_kept = detail::stats_of(mesh, threads).min >= min_before + max_min_gain;
            if (!r.max_min_kept) mesh.points = saved;
        }
        MeanAscentOptions ao = mean;
        ao.move_boundary = false;
        ao.threads = threads;
        ao.locked = locked;
        r.mean = raise_mean(mesh, fixed, ao, &topo);
        return r;
    }

    /// The shape smoothing, then apply(); kept when the minimum did not fall and the mean rose, else apply() alone.
    /// All or nothing: putting back only the vertices of the hexes that fell below the entry minimum made the mixed
    /// hexes between old and new positions invert (measured on cube.off `--tree rd`: 1 hex at 0.3161 against the
    /// entry's 0.3169, then -0.94 after one round of putting back), so that case keeps the plain steps.
    Result apply_shaped(HexMesh& mesh, int threads, const std::vector<std::uint8_t>& locked = {}) const {
        detail::ensure_boundary(mesh);
        const std::vector<Point> saved = mesh.points;
        const QualityStats before = detail::stats_of(mesh, threads);
        ShapeSmoothOptions so = shape;
        so.threads = threads;
        const ShapeSmoothReport sr = shape_smooth(mesh, so, locked);
        if (sr.moved) {
            Result r = apply(mesh, threads, locked);
            r.shape = sr;
            const QualityStats after = detail::stats_of(mesh, threads);
            if (after.inverted == 0 && after.min >= before.min && after.mean > before.mean) {
                r.shape_kept = true;
                return r;
            }
            mesh.points = saved;
        }
        Result r = apply(mesh, threads, locked);
        r.shape = sr;
        return r;
    }

    template <class State>
    void run(State& s, StageReport& st) const {
        st.cells = s.mesh.hexes.size();
        if (!enabled || !s.options.smoothing || s.mesh.hexes.empty()) {
            st.message = "skipped";
            return;
        }
        detail::ensure_boundary(s.mesh);
        const QualityStats before = detail::stats_of(s.mesh, s.options.threads);
        if (before.inverted > 0) {  // both steps need a valid start; the report says so elsewhere
            st.message = "skipped: inverted hexes";
            return;
        }
        const double c0 = static_cast<double>(std::clock()) / CLOCKS_PER_SEC;
        const bool rd = std::is_same_v<typename State::policy_type, RhombicCell>;
        const Result r = rd && shape_rd ? apply_shaped(s.mesh, s.options.threads, s.locked) : apply(s.mesh, s.options.threads, s.locked);
        const QualityStats after = detail::stats_of(s.mesh, s.options.threads);
        if (s.report.smoothing_ran) {
            s.report.smoothing.steps.push_back(MeshReport::SmoothingStep::of(
                "interior", true, after, 0.0, static_cast<double>(std::clock()) / CLOCKS_PER_SEC - c0));
        }
        st.message = (rd && shape_rd ? "shape " + std::to_string(r.shape.iterations) + " iterations, corner energy " +
                                           detail::general_number(r.shape.energy_before, 4) + " -> " + detail::general_number(r.shape.energy_after, 4) +
                                           (r.shape_kept ? " (kept); " : " (undone: minimum fell or no gain); ")
                                     : std::string()) +
                     "max-min " + std::to_string(r.max_min.vertices_moved) + (r.max_min_kept ? "" : " (undone: no gain)") +
                     " and mean " + std::to_string(r.mean.vertices_moved) + " interior vertices moved; min SJ " + detail::general_number(before.min, 4) + " -> " +
                     detail::general_number(after.min, 4) + ", mean " + detail::general_number(before.mean, 4) + " -> " +
                     detail::general_number(after.mean, 4);
    }
};

HEXGEN_NAMESPACE_END
