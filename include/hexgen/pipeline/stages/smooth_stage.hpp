// hexgen/pipeline/stages/smooth_stage.hpp
// SmoothStage: quality improvement (quality/improve.hpp) when MeshOptions::smoothing.
#pragma once
#include <string>

#include "../../quality/improve.hpp"
#include "../pipeline_state.hpp"

HEXGEN_NAMESPACE_BEGIN

/// Quality improvement (skipped when MeshOptions::smoothing is off).
struct SmoothStage {
    /// Budgets of the quality stage (threads and progress are taken from MeshOptions). The pipeline's
    /// defaults are lighter than ImproveOptions' own: 4 flow sweeps, optimisation of hexes below 0.3 in
    /// at most 4 passes, 30 s safety net.
    ImproveOptions improve = [] {
        ImproveOptions o;
        o.flow.iterations = 4;
        o.optimize.threshold = 0.3;
        o.optimize.max_passes = 4;
        o.max_seconds = 30;
        return o;
    }();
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
        io.threads = s.options.threads;
        io.progress = s.options.progress;
        const ImproveReport r = improve_quality(s.mesh, *s.index, io);
        s.report.smoothing_ran = true;
        s.report.smoothing_status = to_string(r.status);
        st.message = "pillow " + detail::general_number(r.pillow.seconds, 3) + " s, untangle " +
                     detail::general_number(r.untangle.seconds, 3) + " s, flow " + detail::general_number(r.flow.seconds, 3) +
                     " s, optimize " + detail::general_number(r.optimize.seconds, 3) + " s, repair " +
                     detail::general_number(r.final_repair.seconds, 3) + " s; " + std::to_string(r.hexes_pillowed) +
                     " hexes pillowed, " + std::to_string(r.off_surface_vertices) + " boundary vertices off the surface";
        if (r.status == ImproveStatus::inverted_remaining)
            s.report.warnings.push_back(std::to_string(r.inverted_remaining) + " inverted hexes remain after smoothing");
        if (s.mesh.boundary.empty()) compute_boundary(s.mesh);
    }
};

HEXGEN_NAMESPACE_END
