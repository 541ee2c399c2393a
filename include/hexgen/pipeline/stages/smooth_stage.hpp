// hexgen/pipeline/stages/smooth_stage.hpp
// SmoothStage: quality improvement (quality/improve.hpp) when MeshOptions::smoothing.
#pragma once
#include <algorithm>
#include <string>

#include "../../conform/validate.hpp"
#include "../../features/feature_pillow.hpp"
#include "../../quality/improve.hpp"
#include "../pipeline_state.hpp"

HEXGEN_NAMESPACE_BEGIN

/// Quality improvement (skipped when MeshOptions::smoothing is off).
struct SmoothStage {
    /// Budgets of the quality stage (threads and progress are taken from MeshOptions). The pipeline's
    /// settings: surface fit after the untangling (every boundary vertex onto the surface, then untangled: measured on
    /// sphere.off, Hausdorff 1.21% -> 0.18% of the diagonal and the worst buffer hexes no longer held flat),
    /// 4 flow sweeps, optimisation of hexes below 0.3 in at most 4 passes (mean-aware), then a max-min sweep
    /// on the worst band (hexes below 0.6, at most 40 passes, stops on stall), then the joint optimisation of
    /// the worst hexes' corners (quality/patch_optimize.hpp: hexes below 0.6, 6 passes of at most 400 hexes;
    /// boundary corners, sharp-turn ones included, may leave the surface by 0.5 edge lengths in patches below
    /// 0.6, never farther than the stage's deviation bound; measured: bunny 0.153 -> 0.20, fandisk 0.088 -> 0.110,
    /// fertility 0.136 -> 0.155, where the one-vertex optimiser had stopped; the larger offset (was 0.15 below
    /// 0.3): anchor 0.107 -> 0.218, bunny 0.293 -> 0.336 after the step, Hausdorff unchanged), the same over the
    /// star of each worst hex's worst corner (run_star: the corner's neighbours move with it; anchor 0.218 ->
    /// 0.241), the polishing flow, then the mean ascent of
    /// the hexes below 0.7 (quality/mean_ascent.hpp, 2 passes, interior vertices of hexes without a boundary vertex
    /// only, nothing within one ring of a hex below 0.3; hexes may fall to 0.5 or the minimum so far, never lower; measured: bunny mean
    /// 0.857 -> 0.864, sphere 0.843 -> 0.857, every closed model min SJ and Hausdorff unchanged). No wall-clock budget: the
    /// iteration budgets bound the work, and a time limit would make the mesh depend on the machine's load
    /// (measured: validity of ~80k-hex meshes changed with the load under the old 30 s limit).
    /// Sharp-turn vertices (the 60 degree test of improve_quality, on the projected boundary) are held by the
    /// untangling and the surface fit only; the flow and the optimisation steps move them (smooth_moves_sharp;
    /// the worst hexes sit at such vertices, often spurious: a coarse quad around a thin tip or over a bend turns
    /// as much as a crease). Measured at default options: see the README sweep (fandisk 0.036 -> 0.112,
    /// decimated-max 0.197 -> 0.300; unlocking them for the untangling and the fit as well made bunny 0.297 ->
    /// 0.065 and pinion 0.118 -> 0.001: the fit then fails and is reverted).
    /// With sliding feature vertices (PipelineState::feature_slide): the sliding vertices of hexes still below this
    /// scaled Jacobian after the smoothing (and release_rings - 1 rings of hexes around them) are freed and the
    /// smoothing runs once more (0: off). Default 0.3.
    double release_below = 0.1;
    /// With sliding feature vertices: after the smoothing, the hexes still below this scaled Jacobian that have a
    /// feature vertex (locked or sliding) get a pillow layer (features/feature_pillow.hpp: the copies are free,
    /// the chain nodes keep their chain edges on the outer side) and the smoothing runs again, before the release
    /// (0: off). These are the hexes a sliding staircase chain holds flat (a boundary quad with two chain edges at
    /// a node, 180 degrees once the node is on the curve, or one folded over the crease). Default 0 (off): measured
    /// with 0.2 and FeatureStage::slide_floor_cap 0.3 (--features auto --feature-slide; fandisk, joint, anchor_dense,
    /// part, pinion, hook) min SJ 0.303 0.332 0.305 0.307 0.158 0.146 against 0.344 0.153 0.149 0.179 0.158 0.108,
    /// but curves within 0.2% 17 21 19 1 102 121 against 16 22 39 3 102 153 (the final stage's guard then refuses
    /// the moves of the chain nodes left short); fandisk's pillow is undone (boundary contacts), see the README.
    double feature_pillow_below = 0;
    ShrinkPillowOptions feature_pillow_options{};  ///< see feature_pillow_below
    int release_rings = 1;  ///< see release_below. Default 1.
    ImproveOptions improve = [] {
        ImproveOptions o;
        o.fit_to_surface = true;
        o.flow.iterations = 4;
        o.optimize.threshold = 0.3;
        o.optimize.max_passes = 4;
        o.run_max_min = true;
        o.run_patch = true;
        o.patch.max_offset = 0.5;
        o.patch.offset_below = 0.6;
        o.patch_moves_sharp = true;
        o.run_star = true;
        o.star.max_offset = 0.5;
        o.star.offset_below = 0.6;
        o.star.max_passes = 3;            // the star patches are 3-5x the plain ones: the worst hexes only
        o.star.max_hexes_per_pass = 40;   // (measured with 6 x 400: bunny 3.4 CPU-s, twice the whole smoothing)
        o.smooth_moves_sharp = true;
        o.run_mean = true;
        o.mean.move_boundary = false;
        o.mean.hold_boundary_hexes = true;
        o.max_seconds = 0;
        o.fit.max_seconds = 0;
        return o;
    }();
    /// With local thin-part refinement (MeshOptions::thin_local, and sharp_levels) the surface fit puts back the vertices of the
    /// hexes it leaves inverted for up to this many rounds (a growing local undo) before it would restore the
    /// whole mesh: the folds next to level changes at the boundary made the 4-round fit revert, leaving the
    /// boundary off the surface (bunny --thin-local --thin-max-levels 2: fit kept,
    /// Hausdorff 3.29% -> 3.15%, mesh valid instead of 1 inverted hex). Default 30.
    int local_fit_restore_rounds = 30;
    /// Copies the per-step quality and the counts of an ImproveReport into the mesh report's block.
    static void fill_report(const ImproveReport& r, MeshReport::Smoothing& out) {
        out = MeshReport::Smoothing{};
        auto add = [&](const char* name, bool ran, const QualityStats& q, double seconds, double cpu_seconds) {
            out.steps.push_back(MeshReport::SmoothingStep::of(name, ran, q, seconds, cpu_seconds));
        };
        add("before", true, r.before, 0.0, 0.0);
        add("pillow", r.pillow.ran, r.pillow.quality, r.pillow.seconds, r.pillow.cpu_seconds);
        add("untangle", r.untangle.ran, r.untangle.quality, r.untangle.seconds, r.untangle.cpu_seconds);
        add("fit", r.fit.ran, r.fit.quality, r.fit.seconds, r.fit.cpu_seconds);
        add("flow", r.flow.ran, r.flow.quality, r.flow.seconds, r.flow.cpu_seconds);
        add("optimize", r.optimize.ran, r.optimize.quality, r.optimize.seconds, r.optimize.cpu_seconds);
        add("max_min", r.max_min.ran, r.max_min.quality, r.max_min.seconds, r.max_min.cpu_seconds);
        add("patch", r.patch.ran, r.patch.quality, r.patch.seconds, r.patch.cpu_seconds);
        add("star", r.star.ran, r.star.quality, r.star.seconds, r.star.cpu_seconds);
        add("polish", r.polish.ran, r.polish.quality, r.polish.seconds, r.polish.cpu_seconds);
        add("mean", r.mean.ran, r.mean.quality, r.mean.seconds, r.mean.cpu_seconds);
        add("repair", r.final_repair.ran, r.final_repair.quality, r.final_repair.seconds, r.final_repair.cpu_seconds);
        out.vertices_fitted = static_cast<std::size_t>(r.fit_report.off_before - r.fit_report.off_after);
        out.fit_reverted = r.fit_report.reverted;
        out.hexes_pillowed = static_cast<std::size_t>(r.hexes_pillowed);
        out.hexes_untangled = static_cast<std::size_t>(r.hexes_untangled);
        out.vertices_moved = static_cast<std::size_t>(r.vertices_moved);
        out.locked_vertices = static_cast<std::size_t>(r.locked_vertices);
        out.off_surface_vertices = static_cast<std::size_t>(r.off_surface_vertices);
        out.deviation_before = r.deviation_before;
        out.deviation_after = r.deviation_after;
        out.time_budget_hit = r.time_budget_hit;
    }
    /// With smooth_moves_sharp: when the smoothed boundary touches itself (validate_mesh: hanging nodes or
    /// coincident vertices), smooth again from the input with the sharp-turn vertices held and keep the result
    /// with fewer contacts. Default on.
    bool retry_on_contact = true;
    static const char* name() { return "smooth"; }
    static MeshStage completes() { return MeshStage::final; }
    static bool is_prefix() { return false; }
    template <class State>
    void run(State& s, StageReport& st) const {
        st.cells = s.mesh.hexes.size();
        if (!s.options.smoothing) {
            st.message = "skipped";
            return;
        }
        ImproveOptions io = improve;
        // local refinement brings level changes to the surface (thin_local, sharp_levels): the same local undo
        if (s.options.thin_local || s.options.sharp_levels > 0) io.fit.restore_rounds = std::max(io.fit.restore_rounds, local_fit_restore_rounds);
        io.threads = s.options.threads;
        io.progress = s.options.progress;
        if (!s.locked.empty()) {  // feature vertices (feature_lock_stage.hpp) replace the sharp-turn locking
            io.locked = s.locked;
            io.feature_angle_deg = 180.0;
            if (!s.feature_slide.empty()) io.slide = &s.feature_slide;  // chain nodes slide along their curve
        }
        // smooth_moves_sharp guard: sharp-turn vertices that slide may bring two sheets of the boundary into
        // contact (a boundary vertex on another boundary quad: measured on part.off at a concave crease); then
        // the smoothing is redone with them held, and the result with fewer such contacts is kept
        HexMesh input_copy;
        // with the feature vertices locked there are no sharp-turn vertices (angle 180), so the redo would be the
        // same run again (measured on part.off --features auto: 2.3 CPU-s for an identical mesh): skipped
        const bool retry = io.smooth_moves_sharp && retry_on_contact && io.feature_angle_deg < 180.0;
        if (retry) input_copy = s.mesh;
        ImproveReport r = improve_quality(s.mesh, *s.index, io);
        auto contacts = [&](const HexMesh& m) {  // boundary touching itself: hanging nodes, coincident vertices
            ValidateOptions vo;
            vo.threads = s.options.threads;
            const MeshValidity v = validate_mesh(m, vo);
            return v.hanging_nodes + v.coincident_vertices;
        };
        if (retry) {
            const std::size_t c1 = contacts(s.mesh);
            if (c1 > 0) {
                ImproveOptions io2 = io;
                io2.smooth_moves_sharp = false;
                ImproveReport r2 = improve_quality(input_copy, *s.index, io2);
                if (contacts(input_copy) < c1) {
                    s.mesh = std::move(input_copy);
                    r = std::move(r2);
                    s.report.warnings.push_back("smoothing redone with the sharp-turn vertices held (" + std::to_string(c1) +
                                                " boundary contacts when they moved)");
                }
            }
        }
        // hexes a sliding chain still holds flat: pillowed, then smoothed again with the chains still sliding
        std::size_t n_pillowed = 0;
        std::string pillow_msg;
        const double pb = s.options.features.pillow_below >= 0 ? s.options.features.pillow_below : feature_pillow_below;
        if (io.slide && pb > 0) {
            std::vector<std::uint8_t> set(s.mesh.hexes.size(), 0);
            for (Index h = 0; h < s.mesh.num_hexes(); ++h) {
                bool held = false;
                for (const Index v : s.mesh.hexes[h]) held = held || (static_cast<std::size_t>(v) < io.locked.size() && io.locked[v]);
                if (held && scaled_jacobian(s.mesh.corners(h)) < pb) set[h] = 1, ++n_pillowed;
            }
            if (n_pillowed > 0) {
                std::vector<Point> tangent(s.mesh.points.size(), Point::Zero());
                for (Index v = 0; v < s.mesh.num_points(); ++v)
                    if (s.feature_slide.slides(v)) tangent[v] = s.feature_slide.tangent(v, s.mesh.points[v]);
                const HexMesh kept_mesh = s.mesh;
                const std::size_t contacts_before = contacts(s.mesh);
                const ShrinkPillowReport pr = pillow_shrink_set(s.mesh, set, s.index.get(), feature_pillow_options, tangent);
                pillow_msg = "; feature pillow of " + std::to_string(n_pillowed) + " hexes below " + detail::general_number(pb, 3) +
                             ": +" + std::to_string(pr.hexes_added) + " hexes (" + std::to_string(pr.inverted_after) + " inverted)";
                if (pr.applied) {
                    io.locked.resize(s.mesh.points.size(), 0);
                    s.locked = io.locked;
                    const QualityStats first = r.before;
                    ImproveReport r2 = improve_quality(s.mesh, *s.index, io);
                    pillow_msg += ", min SJ " + detail::general_number(r.after.min, 3) + " -> " + detail::general_number(r2.after.min, 3);
                    // put back when the layer did not untangle, or when the boundary touches itself more than before
                    // (measured on fandisk: copies of chain nodes on a concave crease that the fit puts back onto the
                    // crease, at their original: coincident vertices)
                    const bool worse_inverted = r2.inverted_remaining > r.inverted_remaining;
                    const bool worse_contacts = !worse_inverted && contacts(s.mesh) > contacts_before;
                    if (worse_inverted || worse_contacts) {
                        s.mesh = kept_mesh;
                        io.locked.resize(s.mesh.points.size());
                        s.locked = io.locked;
                        pillow_msg += worse_inverted ? " (inverted, undone)" : " (boundary contacts, undone)";
                    } else {
                        r = std::move(r2);
                        r.before = first;
                        s.feature_pillowed = true;
                    }
                } else {
                    pillow_msg += " (not applied)";
                }
            }
        }
        // sliding feature vertices that still hold poor hexes: freed (with release_rings - 1 rings of hexes around),
        // then the smoothing runs once more with the others still sliding
        std::size_t n_released = 0;
        const double release = s.options.features.release_below >= 0 ? s.options.features.release_below : release_below;
        if (io.slide && release > 0) {
            std::vector<std::uint8_t> near(s.mesh.points.size(), 0);
            for (Index h = 0; h < s.mesh.num_hexes(); ++h)
                if (scaled_jacobian(s.mesh.corners(h)) < release)
                    for (const Index v : s.mesh.hexes[h]) near[v] = 1;
            for (int ring = 1; ring < release_rings; ++ring)
                for (Index h = 0; h < s.mesh.num_hexes(); ++h) {
                    bool touch = false;
                    for (const Index v : s.mesh.hexes[h]) touch = touch || near[v] == ring;
                    if (touch)
                        for (const Index v : s.mesh.hexes[h]) near[v] = near[v] ? near[v] : static_cast<std::uint8_t>(ring + 1);
                }
            CurveSlide kept = s.feature_slide;
            std::vector<std::uint8_t> lk = io.locked;
            for (std::size_t v = 0; v < lk.size() && v < near.size(); ++v)
                if (near[v] && lk[v] && kept.slides(static_cast<Index>(v))) lk[v] = 0, kept.set(static_cast<Index>(v), invalid_index), ++n_released;
            if (n_released > 0) {
                ImproveOptions io2 = io;
                io2.locked = std::move(lk);
                io2.slide = &kept;
                const QualityStats first = r.before;
                r = improve_quality(s.mesh, *s.index, io2);
                r.before = first;
            }
        }
        s.report.smoothing_ran = true;
        s.report.smoothing_status = to_string(r.status);
        fill_report(r, s.report.smoothing);
        st.message = "pillow " + detail::general_number(r.pillow.seconds, 3) + " s, untangle " +
                     detail::general_number(r.untangle.seconds, 3) + " s, fit " + detail::general_number(r.fit.seconds, 3) +
                     " s (" + std::to_string(r.fit_report.off_before) + " vertices onto the surface" +
                     (r.fit_report.reverted ? ", reverted" : "") + ")"
                     ", flow " + detail::general_number(r.flow.seconds, 3) +
                     " s, optimize " + detail::general_number(r.optimize.seconds, 3) + " s, max-min " +
                     detail::general_number(r.max_min.seconds, 3) + " s, patch " + detail::general_number(r.patch.seconds, 3) +
                      " s, star " + detail::general_number(r.star.seconds, 3) + " s, polish " + detail::general_number(r.polish.seconds, 3) + " s, mean " +
                     detail::general_number(r.mean.seconds, 3) + " s, repair " +
                     detail::general_number(r.final_repair.seconds, 3) + " s, " + detail::general_number(r.cpu_seconds, 3) +
                     " CPU-s in all; min SJ " +
                     detail::general_number(r.before.min, 3) + " -> " + detail::general_number(r.after.min, 3) + "; " +
                     std::to_string(r.hexes_pillowed) + " hexes pillowed, " + std::to_string(r.off_surface_vertices) +
                     " boundary vertices off the surface" +
                     pillow_msg + (n_released > 0 ? "; again with " + std::to_string(n_released) + " sliding feature vertices of poor hexes freed" : std::string());
        if (r.time_budget_hit) s.report.warnings.push_back("smoothing stopped on its time budget (results depend on timing)");
        if (r.status == ImproveStatus::inverted_remaining)
            s.report.warnings.push_back(std::to_string(r.inverted_remaining) + " inverted hexes remain after smoothing");
        if (s.mesh.boundary.empty()) compute_boundary(s.mesh);
    }
};

HEXGEN_NAMESPACE_END
