// hexgen/pipeline/stages/core_stage.hpp
// CoreStage: buffer-zone clearance (boundary/buffer_zone.hpp).
#pragma once
#include <cstdlib>
#include <string>
#include <type_traits>

#include "../../boundary/buffer_zone.hpp"
#include "../../boundary/core_boundary_smooth.hpp"
#include "../../boundary/surface_topology.hpp"
#include "../../features/feature_core_constraint.hpp"
#include "../../tree/rhombic_cell.hpp"
#include "../pipeline_state.hpp"
#include "feature_stage.hpp"

HEXGEN_NAMESPACE_BEGIN

/// Buffer-zone clearance, then (rhombic-dodecahedral tree) the core boundary smoothed before the projection.
struct CoreStage {
    BufferZoneOptions zone{};  ///< threads and progress are taken from MeshOptions; eps_factor: RD tree only
    /// Clearance of an octree core: a vertex is deleted with its hexes when it lies less than eps_octree x the
    /// largest edge of its hexes inside the surface (BufferZoneOptions::eps_factor; the paper's 1/2). Smaller
    /// keeps the core closer to the surface, so convex tips and edges the clearance would cut stay nearer it.
    /// Closed manifold inputs without sharp features only (else eps_factor). MeshOptions::clearance overrides it. Default 0.2 (see MeshOptions::clearance for the measurements).
    double eps_octree = 0.2;
    /// Core boundary smoothing of an RD core (its stepped boundary is not visible from the surface:
    /// boundary/core_boundary_smooth.hpp). Default 5 rounds, not distance-guarded, with the paper's clearance
    /// (zone.eps_factor 0.5). Measured against that default (`--tree rd`, min SJ / Hausdorff % after the whole
    /// pipeline, sphere, tetrahedron, ellipsoid, cube: .348/.23 .214/8.24 .356/.41 .317/1.64): the octree's
    /// clearance 0.2 gave .322/.19 .162/6.23 .374/.28 .317/1.64 (closer, but the minimum lower on two); the octree's
    /// distance guard gave sphere .333, tetrahedron .168; 10 rounds .349 .042 .362 .289 (branch rd5, 2026-12-22).
    CoreSmoothOptions smooth_rd{};
    /// The same for an octree core, distance-guarded (a move may not take a vertex farther from the surface than
    /// its farthest boundary neighbour, nor slide its closest point more than half an edge). Default 10 rounds.
    /// Sweep of the 18 closed models against no smoothing (min SJ after the whole pipeline): igea 0.211 -> 0.484,
    /// spot 0.350 -> 0.456, fertility 0.282 -> 0.497, fandisk 0.121 -> 0.320, anchor 0.231 -> 0.403, hook 0.079
    /// -> 0.264, pinion 0.170 -> 0.303; bunny 0.307 -> 0.244 (README "Measured results" has the whole table).
    /// Its thin_rise stays -1 (vertices where the core is one cell thick do not move). Measured on 7 models (min SJ
    /// after the whole pipeline, base hook .164 lever .217 bunny .317 part .157 fertility .330 armadillo .304
    /// cheese .181), thin_rise 0.25: .170 .238 .296 .118 .331 .304 (Hausdorff 4.89%); 0.5: .175 .374 .300 .106 .493
    /// (Hausdorff 1.45 -> 0.96%) .300 (Hausdorff 4.90 -> 6.50%: fingers). The same rise per move instead of from
    /// the start, 0: .188 .217 .302 .114 .330 .280 cheese .263; 0.25: .115 (a thin tip pulled in) .376 .306 .196 .311
    /// .309 .276. The minimum moves from place to place by up to 0.2 with any change of the core: no setting was
    /// better on every model (branch quality4, 2026-12-22).
    CoreSmoothOptions smooth_octree{.rounds = 10};
    /// The same for an octree core with local thin-part refinement (MeshOptions::thin_local), whose boundary
    /// crosses level changes: the 2-refinement template faces there are smoothed before the projection.
    /// Measured on bunny.obj --thin-local --thin-max-levels 2: buffer hexes folded after projection 439 -> 67,
    /// hexes below 0.2 after smoothing 501 -> 304 (2 rounds: 93 folded, 5: 69). Default 10 rounds.
    CoreSmoothOptions smooth_octree_local{.rounds = 10};
    /// With sharp features (MeshOptions::features), the octree core's smoothing runs with the vertices whose closest
    /// surface point is near a feature curve sliding along it only and those near a corner fixed
    /// (features/feature_core_constraint.hpp; radii 2 finest edges by default).
    FeatureCoreConstraintOptions feature_constraint{};
    /// Rounds of that smoothing (MeshOptions::core_smooth_rounds >= 0 overrides). Default 0 (off): measured with
    /// --features auto, 10 rounds (fandisk, joint, anchor_dense, part, pinion, hook; min SJ / curves within 0.2%):
    /// radius 2: 0.246/23 -> 0.144/31, 0.445/16 -> 0.423/16, 0.204/24 -> 0.341/16, 0.236/0 -> 0.257/0,
    /// 0.034/83 -> 0.304/25, 0.232/87 -> 0.318/61; radius 1: mean min SJ 0.233 -> 0.284 but curves 233 -> 185;
    /// radius 3: 233 -> 194 curves, anchor 0.493 but hook 0.057; radius 1.5 fixed (no sliding): 158 curves;
    /// radius 2, 3 rounds: 239 curves but min SJ anchor 0.135, part 0.078, hook 0.045.
    /// The minimum rises on most models, but fewer chain nodes reach their curve (the final feature stage's
    /// guard holds every hex at the higher mesh minimum), so it is not the default.
    /// Used only with MeshOptions::features.slide (else 0 rounds and eps_factor): the octree clearance with sharp
    /// features too, and 10 rounds of the feature-constrained core smoothing (measured: README "Sharp features").
    int feature_rounds = 10;
    bool features_octree_clearance = true;  ///< eps_octree also with sharp features (off: eps_factor). Default on.
    static const char* name() { return "core"; }
    static MeshStage completes() { return MeshStage::core; }
    static bool is_prefix() { return false; }
    template <class State>
    void run(State& s, StageReport& st) const {
        BufferZoneOptions zo = zone;
        zo.threads = s.options.threads;
        const bool rd = std::is_same_v<typename State::policy_type, RhombicCell>;
        // on an open or non-manifold input the inside is the winding number's guess: the paper's clearance there
        // (measured at 0.2 on elephant-with-holes: min SJ 0.149 -> 0.006); with sharp features too (measured at
        // 0.2 on fandisk --features auto: Hausdorff 1.31% -> 0.49%, min SJ 0.246 -> 0.487, but curves within
        // 0.2% 23 -> 12 of 35, corners matched 23 -> 20: the feature stages were tuned on the paper's core)
        const bool closed_manifold = s.report.input_topology.closed && s.report.input_topology.manifold;
        const bool features = s.options.features.mode != MeshOptions::Features::Mode::none;
        if (!rd && closed_manifold && (!features || (features_octree_clearance && s.options.features.slide))) zo.eps_factor = eps_octree;
        if (s.options.clearance >= 0) zo.eps_factor = s.options.clearance;
        if (zo.keep_components == 0 && s.report.input.num_components > 0) zo.keep_components = s.report.input.num_components;
        zo.progress = s.options.progress;
        // the fills put back hexes judged inside by the signed distance, whose sign is only a guess on an open
        // or non-manifold input (measured: elephant-with-holes min SJ 0.008 -> 0.001, dragon mean SJ 0.853 ->
        // 0.841 with them): there they are off
        if (!s.report.input_topology.manifold) zo.fill_pinches = zo.fill_tunnels = false;
        st.cells = s.mesh.hexes.size();
        BufferZoneResult z = clear_buffer_zone(s.mesh, *s.index, zo);
        SurfaceTopology topo = boundary_topology(z.core);
        // MeshOptions::topology_restore: a core whose boundary differs from a closed manifold input's is cleared
        // again from the same mesh with the topology restoration (rule 6), kept when it is at least as close
        const SurfaceTopology& in = s.report.input_topology;
        auto off = [&](const SurfaceTopology& t) {
            return std::abs(static_cast<std::int64_t>(t.components) - static_cast<std::int64_t>(in.components)) +
                   std::abs(t.euler_total() - in.euler_total());
        };
        if (s.options.topology_restore && !zo.restore_topology && in.closed && in.manifold && !z.core.hexes.empty() &&
            off(topo) > 0) {
            BufferZoneOptions zr = zo;
            zr.restore_topology = true;
            BufferZoneResult z2 = clear_buffer_zone(s.mesh, *s.index, zr);
            SurfaceTopology t2 = boundary_topology(z2.core);
            s.report.core_euler_plain = topo.euler_total();
            if (!z2.core.hexes.empty() && t2.closed && t2.manifold && off(t2) <= off(topo) && z2.report.restored_kept > 0) {
                z = std::move(z2);
                topo = std::move(t2);
                s.report.core_restored = true;
            }
        }
        s.report.buffer_zone = z.report;
        if (z.core.hexes.empty())
            throw Error("no hex lies inside the surface: it encloses nothing, or it is thinner than the cells "
                        "(finest edge " + detail::general_number(s.report.finest_size, 4) + "; try a smaller --size)");
        s.mesh = std::move(z.core);
        s.report.core_topology = std::move(topo);
        if (s.report.core_restored)
            st.message = "topology restoration: " + std::to_string(s.report.buffer_zone.restored_kept) + " hexes kept as bridges (core chi " +
                         std::to_string(s.report.core_euler_plain) + " -> " + std::to_string(s.report.core_topology.euler_total()) + ")";
        CoreSmoothOptions so = rd ? smooth_rd : (s.options.thin_local ? smooth_octree_local : smooth_octree);
        // with sharp features the core's edges and corners are where the chains go: the vertices near them are
        // held (slide along the curves, corners fixed)
        const bool feature_core = !rd && features;
        if (feature_core) so.rounds = s.options.features.slide ? feature_rounds : 0;
        if (s.options.core_smooth_rounds >= 0) so.rounds = s.options.core_smooth_rounds;
        so.threads = s.options.threads;
        // the octree core's smoothing is distance-guarded (it keeps thin parts and corners within reach);
        // the RD core's is not: its boundary must turn toward the surface to be visible from it
        CoreSmoothReport cs;
        std::string held;
        if (rd) {
            cs = smooth_core_boundary(s.mesh, so);
        } else if (feature_core && so.rounds > 0) {
            const FeatureSet fs = FeatureStage::feature_set_of(*s.surface, s.options);
            FeatureCoreConstraintOptions fo = feature_constraint;
            const FeatureCoreConstraint c(s.mesh, *s.index, fs, s.report.finest_size, fo);
            cs = smooth_core_boundary(s.mesh, so, *s.index, c);
            held = ", " + std::to_string(c.fixed()) + " fixed and " + std::to_string(c.sliding()) + " sliding near features";
        } else {
            cs = smooth_core_boundary(s.mesh, so, *s.index);
        }
        if (cs.rounds > 0) st.message += (st.message.empty() ? "" : "; ") + std::to_string(cs.moves) + " core boundary vertex moves in " + std::to_string(cs.rounds) + " rounds" + held;
    }
};

HEXGEN_NAMESPACE_END
