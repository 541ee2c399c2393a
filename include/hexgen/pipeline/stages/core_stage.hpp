// hexgen/pipeline/stages/core_stage.hpp
// CoreStage: buffer-zone clearance (boundary/buffer_zone.hpp).
#pragma once
#include <string>
#include <type_traits>

#include "../../boundary/buffer_zone.hpp"
#include "../../boundary/core_boundary_smooth.hpp"
#include "../../tree/rhombic_cell.hpp"
#include "../pipeline_state.hpp"

HEXGEN_NAMESPACE_BEGIN

/// Buffer-zone clearance, then (rhombic-dodecahedral tree) the core boundary smoothed before the projection.
struct CoreStage {
    BufferZoneOptions zone{};  ///< threads and progress are taken from MeshOptions
    /// Core boundary smoothing of an RD core (its stepped boundary is not visible from the surface:
    /// boundary/core_boundary_smooth.hpp). Default 5 rounds.
    CoreSmoothOptions smooth_rd{};
    /// The same for an octree core, distance-guarded (a move may not take a vertex farther from the surface than
    /// its farthest boundary neighbour, nor slide its closest point more than half an edge). Default 10 rounds.
    /// Sweep of the 18 closed models against no smoothing (min SJ after the whole pipeline): igea 0.211 -> 0.484,
    /// spot 0.350 -> 0.456, fertility 0.282 -> 0.497, fandisk 0.121 -> 0.320, anchor 0.231 -> 0.403, hook 0.079
    /// -> 0.264, pinion 0.170 -> 0.303; bunny 0.307 -> 0.244 (README "Measured results" has the whole table).
    CoreSmoothOptions smooth_octree{.rounds = 10};
    /// The same for an octree core with local thin-part refinement (MeshOptions::thin_local), whose boundary
    /// crosses level changes: the 2-refinement template faces there are smoothed before the projection.
    /// Measured on bunny.obj --thin-local --thin-max-levels 2: buffer hexes folded after projection 439 -> 67,
    /// hexes below 0.2 after smoothing 501 -> 304 (2 rounds: 93 folded, 5: 69). Default 10 rounds.
    CoreSmoothOptions smooth_octree_local{.rounds = 10};
    static const char* name() { return "core"; }
    static MeshStage completes() { return MeshStage::core; }
    static bool is_prefix() { return false; }
    template <class State>
    void run(State& s, StageReport& st) const {
        BufferZoneOptions zo = zone;
        zo.threads = s.options.threads;
        if (zo.keep_components == 0 && s.report.input.num_components > 0) zo.keep_components = s.report.input.num_components;
        zo.progress = s.options.progress;
        // the fills put back hexes judged inside by the signed distance, whose sign is only a guess on an open
        // or non-manifold input (measured: elephant-with-holes min SJ 0.008 -> 0.001, dragon mean SJ 0.853 ->
        // 0.841 with them): there they are off
        if (!s.report.input_topology.manifold) zo.fill_pinches = zo.fill_tunnels = false;
        st.cells = s.mesh.hexes.size();
        BufferZoneResult z = clear_buffer_zone(s.mesh, *s.index, zo);
        s.report.buffer_zone = z.report;
        if (z.core.hexes.empty())
            throw Error("no hex lies inside the surface: it encloses nothing, or it is thinner than the cells "
                        "(finest edge " + detail::general_number(s.report.finest_size, 4) + "; try a smaller --size)");
        s.mesh = std::move(z.core);
        s.report.core_topology = boundary_topology(s.mesh);
        const bool rd = std::is_same_v<typename State::policy_type, RhombicCell>;
        CoreSmoothOptions so = rd ? smooth_rd : (s.options.thin_local ? smooth_octree_local : smooth_octree);
        // with sharp features the core's edges and corners are where the chains go: its steps stay as they are
        // (the feature stages were measured on unsmoothed cores)
        if (!rd && s.options.features.mode != MeshOptions::Features::Mode::none) so.rounds = 0;
        if (s.options.core_smooth_rounds >= 0) so.rounds = s.options.core_smooth_rounds;
        so.threads = s.options.threads;
        // the octree core's smoothing is distance-guarded (it keeps thin parts and corners within reach);
        // the RD core's is not: its boundary must turn toward the surface to be visible from it
        const CoreSmoothReport cs = rd ? smooth_core_boundary(s.mesh, so) : smooth_core_boundary(s.mesh, so, *s.index);
        if (cs.rounds > 0) st.message = std::to_string(cs.moves) + " core boundary vertex moves in " + std::to_string(cs.rounds) + " rounds";
    }
};

HEXGEN_NAMESPACE_END
