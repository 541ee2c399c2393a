// hexgen/pipeline/stages/feature_stage.hpp
// FeatureStage: sharp-feature preservation inside the pipeline (MeshOptions::features).
//
// Input: the pipeline state after the buffer layers, the feature-lock stage (feature_lock_stage.hpp: features
// placed on the projected mesh and held by the smoothing), smoothing and snap (boundary vertices on the surface),
// the input surface and its SurfaceIndex. The chains are found again here (the locked vertices lie on their
// curves, so the shortest paths go through them) and the feature vertices the lock stage left short are moved. Features come from detect_features (mode detect, angle from the options)
// or read_feature_file (mode file; a malformed or out-of-range file fails the stage with file:line).
// Method: boundary pillowing first when a hex still has two or more boundary faces (such a hex cannot follow a
// sharp edge), then preserve_features (features/preserve_features.hpp): corners -> mesh vertices, curves ->
// Dijkstra chains of boundary edges projected onto the curve, untangling and quality improvement with the
// feature vertices locked. Moves that make the boundary touch itself (new hanging nodes or coincident
// vertices, boundary/boundary_contacts.hpp) are undone and the distances measured again. Guard: when the preservation leaves inverted hexes that the mesh did not have
// before, the stage keeps the mesh as it was (report.features.reverted) - features never cost validity.
// Output: s.mesh (points moved; topology changed only by the pillow layer), report.features filled.
#pragma once
#include <algorithm>
#include <limits>
#include <string>

#include "../../features/undo_contacts.hpp"
#include "../../features/detect_features.hpp"
#include "../../features/feature_file.hpp"
#include "../../features/feature_pillow.hpp"
#include "../../features/preserve_features.hpp"
#include "../../quality/boundary_pillow.hpp"
#include "../pipeline_state.hpp"

HEXGEN_NAMESPACE_BEGIN

/// Sharp-feature preservation (skipped when MeshOptions::features.mode is none).
struct FeatureStage {
    PreserveOptions preserve = [] {  ///< threads are taken from MeshOptions
        PreserveOptions o;
        o.max_seconds = 10;
        o.slide = true;  // with MeshOptions::features.slide: chain nodes on their curve slide in the locked quality passes
        return o;
    }();
    double tolerance = 0.002;  ///< distance target curve <-> chain, relative to the diagonal (report only). Default 0.2%.
    bool pillow = true;        ///< insert a boundary pillow layer first when some hex has >= 2 boundary faces. Default on.
    bool reuse_chains = false;  ///< keep the chains FeatureLockStage placed (PipelineState::feature_chains) instead of
                                ///< searching again. Default off: measured on fandisk, same min SJ (0.246), features stage
                                ///< 1.00 -> 0.83 CPU-s, but 24 -> 21 curves within 0.2% (the search on the smoothed
                                ///< mesh finds better chains for some curves).
    /// With MeshOptions::features.slide: PreserveOptions::floor_cap of the moves (hexes above it may go down to it,
    /// so a mesh whose minimum the feature pillowing raised still lets the chain nodes reach their curve; 0: none).
    /// Default 0 (MeshOptions::features.floor_cap overrides it when >= 0).
    double slide_floor_cap = 0;
    static const char* name() { return "features"; }
    static MeshStage completes() { return MeshStage::final; }
    static bool is_prefix() { return false; }

    /// The feature set the options ask for (detected or read from the file); throws hexgen::Error on a bad file.
    static FeatureSet feature_set_of(const SurfaceMesh& surface, const MeshOptions& options) {
        FeatureOptions fo;
        fo.angle_degrees = options.features.angle_degrees;
        if (options.features.mode == MeshOptions::Features::Mode::file)
            return read_feature_file(options.features.file, surface, fo);
        return detect_features(surface, fo);
    }

    /// The common start of both feature stages: boundary quads computed, a copy of the mesh to restore and
    /// its inverted-hex count, then (when `pillow_first` and some hex has >= 2 boundary faces) a boundary pillow.
    struct Start {
        HexMesh before;
        Index inverted_before = 0;
    };
    static Index count_inverted(const HexMesh& mesh) {
        Index n = 0;
        for (Index h = 0; h < mesh.num_hexes(); ++h) n += scaled_jacobian(mesh.corners(h)) <= 0 ? 1 : 0;
        return n;
    }
    static Start start(HexMesh& mesh, bool pillow_first, int threads) {
        if (mesh.boundary.empty()) compute_boundary(mesh);
        Start out{mesh, count_inverted(mesh)};
        if (pillow_first && count_multi_boundary_hexes(mesh) > 0) {
            PillowOptions po;
            po.threads = threads;
            pillow_boundary(mesh, po);
        }
        return out;
    }

    template <class State>
    void run(State& s, StageReport& st) const {
        st.cells = s.mesh.hexes.size();
        using Mode = MeshOptions::Features::Mode;
        if (s.options.features.mode == Mode::none) {
            st.message = "off";
            return;
        }
        MeshReport::Features& fr = s.report.features;
        fr.ran = true;
        fr.source = s.options.features.mode == Mode::file ? s.options.features.file : std::string("detect");
        fr.tolerance = tolerance;
        const auto t0 = std::chrono::steady_clock::now();
        // feature ids refer to the input's vertices; the index keeps them (it repairs orientation only)
        const FeatureSet fs = feature_set_of(*s.surface, s.options);
        fr.curves_found = fs.curves.size();
        fr.corners_found = fs.corners.size();
        if (fs.curves.empty() && fs.corners.empty()) {
            st.message = "no features";
            fr.seconds = detail::pipeline_seconds(t0);
            return;
        }
        const auto [before, inverted_before] = start(s.mesh, pillow, s.options.threads);
        const std::vector<Point> reference = s.mesh.points;
        const std::vector<BoundaryContact> contacts_before = boundary_contacts(s.mesh, contact_tolerance);
        PreserveOptions po = preserve;
        po.threads = s.options.threads;
        po.slide = po.slide && s.options.features.slide;
        // with feature pillowing the lock stage's chains are kept: a new search finds chains through the copies,
        // which turn again (measured on fandisk: 0 -> 497 turn hexes)
        const bool reuse = (reuse_chains || s.options.features.pillow || s.feature_pillowed) && !s.feature_chains.empty();
        const double cap = s.options.features.floor_cap >= 0 ? s.options.features.floor_cap : slide_floor_cap;
        if (s.options.features.slide && cap > 0) po.floor_cap = cap;
        FeatureReport r = preserve_features(s.mesh, *s.index, fs, po, reuse ? &s.feature_chains : nullptr);
        // moves that made the boundary touch itself are undone (the mesh stays conforming), distances again
        if (undo_new_contacts(s.mesh, reference, contacts_before) > 0) update_feature_report(r, s.mesh, *s.index, fs, po);
        if (count_inverted(s.mesh) > inverted_before) {
            s.mesh = before;
            fr.reverted = true;
            s.report.warnings.push_back("feature preservation left " + std::to_string(count_inverted(s.mesh)) +
                                        " inverted hexes; the mesh without features was kept");
        }
        fr.curves_preserved = fr.reverted ? 0 : static_cast<std::size_t>(r.curves_preserved);
        fr.corners_matched = fr.reverted ? 0 : static_cast<std::size_t>(r.corners_matched);
        const double diag = s.index->diagonal() > 0 ? s.index->diagonal() : 1.0;
        fr.curve_distance.assign(fs.curves.size(), -1.0);
        fr.curve_target_distance.assign(fs.curves.size(), -1.0);
        fr.curve_nodes_short.assign(fs.curves.size(), 0);
        fr.max_distance = 0;
        fr.curves_within_tolerance = 0;
        if (!fr.reverted) {
            for (std::size_t i = 0; i < r.chains.size(); ++i) {
                if (!r.chains[i].preserved) continue;
                fr.curve_distance[i] = r.chains[i].hausdorff / diag;
                fr.curve_target_distance[i] = r.chains[i].target_hausdorff / diag;
                fr.curve_nodes_short[i] = static_cast<std::size_t>(r.chains[i].nodes_short);
                fr.max_distance = std::max(fr.max_distance, fr.curve_distance[i]);
                fr.curves_within_tolerance += fr.curve_distance[i] <= tolerance ? 1 : 0;
            }
        }
        fr.nodes_backed_off = static_cast<std::size_t>(r.feature_nodes_backed_off);
        fr.hexes_over_curve = static_cast<std::size_t>(r.hexes_over_curve);
        fr.hexes_over_patch = static_cast<std::size_t>(r.hexes_over_patch);
        fr.hexes_curve_turn = fr.reverted ? 0 : static_cast<std::size_t>(count_curve_turn_hexes(s.mesh, r));
        fr.seconds = detail::pipeline_seconds(t0);
        st.message = std::to_string(fr.curves_preserved) + " of " + std::to_string(fr.curves_found) + " curves, " +
                     std::to_string(fr.corners_matched) + " of " + std::to_string(fr.corners_found) + " corners, max distance " +
                     detail::general_number(100 * fr.max_distance, 3) + "% of diagonal" + (fr.reverted ? ", reverted" : "") +
                     "; chains " + detail::general_number(r.seconds_match, 3) + " s, move " +
                     detail::general_number(r.seconds_move, 3) + " s, quality " + detail::general_number(r.seconds_improve, 3) + " s";
        if (s.mesh.boundary.empty()) compute_boundary(s.mesh);
    }
};

HEXGEN_NAMESPACE_END
