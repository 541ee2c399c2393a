// hexgen/pipeline/stages/feature_lock_stage.hpp
// FeatureLockStage: sharp features put on the mesh before the smoothing, and held there by it.
//
// Runs between the buffer stage and the smoothing when MeshOptions::features.mode is not none,
// MeshOptions::features.lock and MeshOptions::smoothing are on (otherwise it does nothing). Same method as FeatureStage (boundary pillow layer
// first when a hex has two or more boundary faces, then preserve_features: corners -> mesh vertices, curves ->
// Dijkstra chains projected onto the curve with guarded moves), on the projected mesh, whose hexes still have
// room to move. The feature vertices that reached their curve or corner go into PipelineState::locked, which
// the smoothing stage (smooth_stage.hpp) and so its untangling, fit, flow and optimisation never move: the
// whole smoothing then works around the features instead of the final FeatureStage fighting the smoothed mesh
// (measured on the six CAD models, see the README). Guard: when the preservation leaves more inverted hexes
// than the mesh had, the mesh is put back and nothing is locked; moves (fit or features) that make the boundary
// touch itself (new hanging nodes / coincident vertices, boundary/boundary_contacts.hpp) are undone first. The final FeatureStage still runs (chains,
// remaining moves, report).
#pragma once
#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

#include "../../quality/surface_fit.hpp"
#include "../../quality/untangle.hpp"
#include "../../features/undo_contacts.hpp"
#include "../../features/feature_pillow.hpp"
#include "feature_stage.hpp"

HEXGEN_NAMESPACE_BEGIN

/// Feature preservation before the smoothing, with the preserved vertices locked for it (see the header comment).
struct FeatureLockStage {
    /// FeatureStage's settings, but every hex a move touches must end at scaled Jacobian >= 0.1, also one that
    /// was worse on entry (the projected mesh has inverted hexes; measured on fandisk with the entry bound: hexes
    /// at 1e-15 held by locked, collinear chain nodes, which the smoothing could not repair). Threads are taken
    /// from MeshOptions.
    PreserveOptions preserve = [] {
        PreserveOptions o = FeatureStage{}.preserve;
        o.quality_floor = 0.1;
        o.floor_everywhere = true;
        o.slide = false;  // measured with it: fandisk 35 -> 34, anchor 41 -> 40 curves within 0.2% (features5)
        return o;
    }();
    bool pillow = true;  ///< boundary pillow layer first when some hex has >= 2 boundary faces. Default on.
    double unlock_below = 0.2;  ///< feature vertices of hexes below this scaled Jacobian (and unlock_rings - 1 hex
                                ///< rings around them) are not locked (0: lock all). Default 0.2.
    int unlock_rings = 1;       ///< see unlock_below. Default 1.
    bool slide = true;  ///< with MeshOptions::features.slide: locked chain nodes (not corners) slide along their curve
                        ///< in the smoothing instead of staying fixed (PipelineState::feature_slide,
                        ///< quality/curve_slide.hpp). Default on.
    bool slide_freed = true;  ///< with slide: the chain nodes on their curve next to poor hexes (unlock_below) stay
                              ///< locked and slide instead of being freed (SmoothStage::release_below frees those
                              ///< still next to poor hexes after the smoothing). Default on.
    bool force_onto_curve = false;  ///< with slide: the chain nodes the guarded placement left short are put onto
                                    ///< their curve (closest point) and untangled with the chain sliding; the nodes of
                                    ///< hexes still inverted go back (up to 4 rounds, else all). Default off: measured
                                    ///< (clearance 0.2, core smoothing 10, no release) fandisk 35/35 and anchor 41/43
                                    ///< curves either way, part 3 -> 0 of 5, pinion 109 -> 106 of 122 and 10.4 -> 20.4 CPU-s.
    bool fit_first = true;  ///< untangle and fit the boundary to the surface (as the smoothing does first) before
                            ///< placing the features. Default on.
    /// Feature pillowing (features/feature_pillow.hpp): a pillow layer around the hexes in which a chain turns.
    enum class TurnPillow {
        off,           ///< none
        before_moves,  ///< chains found, turn hexes pillowed, then the same chains placed
        after_moves    ///< chains found and placed, then the turn hexes pillowed (the smoothing repairs the layer)
    };
    /// Default off (MeshOptions::features.pillow turns after_moves on): the copies are now placed from the corner
    /// geometry (feature_pillow.hpp), which leaves 5-107 of 710-1,878 new hexes inverted (fandisk 65, was 160-271
    /// with copies moved towards the opposite corner), untangled to 0; every turn hex and every hex with more than
    /// two edges on a curve is gone on fandisk, joint, anchor, part (final stage keeping these chains), but the
    /// smoothing ends lower than without: min SJ fandisk 0.246 -> 0.178, joint 0.445 -> 0.248, anchor 0.204 ->
    /// 0.189, part 0.199 -> 0.000, curves within 0.2% 24 -> 14, 16 -> 11, 24 -> 11 (the layer's copies next to
    /// locked chain nodes; measured --features auto --feature-pillow; before_moves on fandisk: 5/35, min 0.201).
    TurnPillow turn_pillow = TurnPillow::off;
    ShrinkPillowOptions turn_pillow_options{};  ///< see turn_pillow
    static const char* name() { return "feature-lock"; }
    static MeshStage completes() { return MeshStage::final; }
    static bool is_prefix() { return false; }

    template <class State>
    void run(State& s, StageReport& st) const {
        st.cells = s.mesh.hexes.size();
        s.locked.clear();
        s.feature_slide = {};
        s.feature_chains = {};
        s.feature_pillowed = false;
        if (s.options.features.mode == MeshOptions::Features::Mode::none || !s.options.smoothing || !s.options.features.lock) {
            st.message = "off";
            return;
        }
        const FeatureSet fs = FeatureStage::feature_set_of(*s.surface, s.options);
        if (fs.curves.empty() && fs.corners.empty()) {
            st.message = "no features";
            return;
        }
        const auto [before, inverted_before] = FeatureStage::start(s.mesh, pillow, s.options.threads);
        std::vector<Point> reference = s.mesh.points;  // after the pillow layer: the ids the moves use
        std::vector<BoundaryContact> contacts_before = boundary_contacts(s.mesh, contact_tolerance);
        std::size_t undone = 0;
        const auto t_fit = std::chrono::steady_clock::now();
        if (fit_first) {
            // the smoothing's first two steps, so that the features are put on the mesh it will smooth: a
            // vertex that the fit later puts on a crease next to locked chain nodes flattens its hex for good
            // (measured on fandisk without this: hexes at SJ 1e-15 after the fit, min SJ 0.0056 at the end)
            UntangleOptions uo;
            uo.threads = s.options.threads;
            uo.max_seconds = 0;
            untangle(s.mesh, *s.index, uo);
            SurfaceFitOptions fo;
            fo.threads = s.options.threads;
            fo.max_seconds = 0;
            fit_boundary_to_surface(s.mesh, *s.index, fo);
        }
        const double seconds_fit = detail::pipeline_seconds(t_fit);
        PreserveOptions po = preserve;
        po.threads = s.options.threads;
        const bool slide_on = slide && s.options.features.slide;
        const bool slide_freed_on = slide_on && slide_freed, force_on = slide_on && force_onto_curve;
        std::string fp_msg;
        auto pillow_turns = [&](const FeatureReport& fr) {
            const std::vector<std::uint8_t> set = curve_turn_hexes(s.mesh, fr);
            const std::vector<Point> tangent = chain_tangents(s.mesh, fr);
            const ShrinkPillowReport pr = pillow_shrink_set(s.mesh, set, s.index.get(), turn_pillow_options, tangent);
            fp_msg = "feature pillow: " + std::to_string(pr.set_hexes) + " turn hexes, +" + std::to_string(pr.hexes_added) +
                     " hexes" + (pr.applied ? "" : " (not applied)") + " (" + std::to_string(pr.inverted_after) + " inverted), ";
            if (pr.applied && pr.inverted_after > 0) {
                UntangleOptions uo;
                uo.threads = s.options.threads;
                uo.max_seconds = 0;
                const UntangleReport ur = untangle(s.mesh, *s.index, uo);
                fp_msg += "untangled " + std::to_string(ur.inverted_before) + " -> " + std::to_string(ur.inverted_remaining) + ", ";
            }
            return pr.applied;
        };
        const TurnPillow turn_pillow =
            this->turn_pillow == TurnPillow::off && s.options.features.pillow ? TurnPillow::after_moves : this->turn_pillow;
        FeatureChains pre_chains;
        if (turn_pillow == TurnPillow::before_moves) {
            // chains found on the fitted mesh, the hexes in which they turn pillowed while the mesh is still well
            // shaped, then the same chains placed
            PreserveOptions find = po;
            find.place = false;
            const FeatureReport r0 = preserve_features(s.mesh, *s.index, fs, find);
            undone += undo_new_contacts(s.mesh, reference, contacts_before);  // the fit's, before the ids change
            if (pillow_turns(r0)) {
                // contacts are listed by boundary quad, which the layer renumbered: measured again from here
                reference = s.mesh.points;
                contacts_before = boundary_contacts(s.mesh, contact_tolerance);
            }
            pre_chains = chains_of(r0);
        }
        FeatureReport r = preserve_features(s.mesh, *s.index, fs, po, pre_chains.empty() ? nullptr : &pre_chains);
        // moves that pulled the boundary onto itself (measured on part: 1 -> 5 hanging nodes) are undone
        undone += undo_new_contacts(s.mesh, reference, contacts_before);
        if (FeatureStage::count_inverted(s.mesh) > inverted_before) {
            s.mesh = before;
            st.message = "reverted (" + std::to_string(FeatureStage::count_inverted(s.mesh)) + " inverted hexes); nothing locked";
            return;
        }
        std::size_t n_forced = 0;
        if (force_on) {  // every chain node onto its curve, then untangled with the chain sliding
            const double tol0 = 1e-9 * (s.index->diagonal() > 0 ? s.index->diagonal() : 1.0);
            const std::vector<Point> prev = s.mesh.points;
            std::vector<std::uint8_t> forced(s.mesh.points.size(), 0), lk(s.mesh.points.size(), 0);
            CurveSlide cs = curve_slide_of(fs);
            for (const Index v : r.corner_nodes)
                if (v != invalid_index) lk[v] = 1;
            for (Index v = 0; v < s.mesh.num_points(); ++v) {
                if (r.constraint[v] != VertexConstraint::curve || r.curve_of_vertex[v] == invalid_index || lk[v]) continue;
                lk[v] = 1;
                cs.set(v, r.curve_of_vertex[v]);
                const CurvePoint cp = closest_point_on_polyline(s.mesh.points[v], fs.curves[static_cast<std::size_t>(r.curve_of_vertex[v])].points);
                if (cp.distance > tol0) s.mesh.points[v] = cp.point, forced[v] = 1, ++n_forced;
            }
            for (int round = 0; round < 4 && n_forced > 0; ++round) {
                UntangleOptions uo;
                uo.threads = s.options.threads;
                uo.max_seconds = 0;
                uo.locked = lk;
                uo.slide = &cs;
                untangle(s.mesh, *s.index, uo);
                if (FeatureStage::count_inverted(s.mesh) <= inverted_before) break;
                for (Index h = 0; h < s.mesh.num_hexes(); ++h)
                    if (scaled_jacobian(s.mesh.corners(h)) <= 0)
                        for (const Index v : s.mesh.hexes[h])
                            if (forced[v]) s.mesh.points[v] = prev[v], forced[v] = 0, --n_forced;
            }
            if (FeatureStage::count_inverted(s.mesh) > inverted_before) s.mesh.points = prev, n_forced = 0;
        }
        if (turn_pillow == TurnPillow::after_moves) {
            const Index np_before = s.mesh.num_points();
            if (pillow_turns(r)) {
                // the copies are free: boundary copies stay on the surface, the others are interior
                r.constraint.resize(s.mesh.points.size(), VertexConstraint::interior);
                r.curve_of_vertex.resize(s.mesh.points.size(), invalid_index);
                for (const BoundaryQuad& q : s.mesh.boundary)
                    for (const Index v : q.nodes)
                        if (v >= np_before) r.constraint[v] = VertexConstraint::surface;
            }
        }
        // lock the feature vertices that are on their curve / at their corner
        const SurfaceMesh& sm = s.index->surface();
        const double tol = 1e-9 * (s.index->diagonal() > 0 ? s.index->diagonal() : 1.0);
        s.locked.assign(s.mesh.points.size(), 0);
        std::size_t n_locked = 0, n_feature = 0;
        for (std::size_t i = 0; i < r.corner_nodes.size(); ++i) {
            const Index v = r.corner_nodes[i];
            if (v == invalid_index) continue;
            ++n_feature;
            if ((s.mesh.points[v] - sm.points[fs.corners[i]]).norm() <= tol) s.locked[v] = 1, ++n_locked;
        }
        for (Index v = 0; v < s.mesh.num_points(); ++v) {
            if (r.constraint[v] != VertexConstraint::curve || r.curve_of_vertex[v] == invalid_index) continue;
            ++n_feature;
            const FeatureCurve& c = fs.curves[static_cast<std::size_t>(r.curve_of_vertex[v])];
            if (closest_point_on_polyline(s.mesh.points[v], c.points).distance <= tol) s.locked[v] = 1, ++n_locked;
        }
        // free the feature vertices near hexes still poor (SJ < unlock_below): the smoothing must be able to
        // repair those (measured on fandisk: locked neighbours held hexes flattened by the fit at SJ 0.003)
        std::size_t n_freed = 0;
        if (unlock_below > 0) {
            std::vector<std::uint8_t> near(s.mesh.points.size(), 0);
            for (Index h = 0; h < s.mesh.num_hexes(); ++h)
                if (scaled_jacobian(s.mesh.corners(h)) < unlock_below)
                    for (const Index v : s.mesh.hexes[h]) near[v] = 1;
            for (int ring = 1; ring < unlock_rings; ++ring) {
                for (Index h = 0; h < s.mesh.num_hexes(); ++h) {
                    bool touch = false;
                    for (const Index v : s.mesh.hexes[h]) touch = touch || near[v] == ring;
                    if (touch)
                        for (const Index v : s.mesh.hexes[h]) near[v] = near[v] ? near[v] : static_cast<std::uint8_t>(ring + 1);
                }
            }
            for (std::size_t v = 0; v < near.size(); ++v)
                if (near[v] && s.locked[v] && !(slide_freed_on && r.constraint[v] == VertexConstraint::curve)) s.locked[v] = 0, ++n_freed, --n_locked;
        }
        // two locked vertices at one position (chain nodes of two curves projected onto a shared end) could
        // never be separated by the smoothing: neither is locked
        {
            std::vector<Index> lv;
            for (Index v = 0; v < s.mesh.num_points(); ++v)
                if (s.locked[v]) lv.push_back(v);
            std::sort(lv.begin(), lv.end(), [&](Index a, Index b) { return s.mesh.points[a].x() < s.mesh.points[b].x(); });
            std::vector<Index> clash;
            for (std::size_t i = 0; i < lv.size(); ++i)
                for (std::size_t j = i + 1; j < lv.size() && s.mesh.points[lv[j]].x() - s.mesh.points[lv[i]].x() <= 1e3 * tol; ++j)
                    if ((s.mesh.points[lv[j]] - s.mesh.points[lv[i]]).norm() <= 1e3 * tol) clash.push_back(lv[i]), clash.push_back(lv[j]);
            for (const Index v : clash)
                if (s.locked[v]) s.locked[v] = 0, ++n_freed, --n_locked;
        }
        // the locked chain nodes slide along their curve in the smoothing (corners stay)
        Index n_slide = 0;
        if (slide_on) {
            CurveSlide cs = curve_slide_of(fs);
            std::vector<std::uint8_t> corner(s.mesh.points.size(), 0);
            for (const Index v : r.corner_nodes)
                if (v != invalid_index) corner[v] = 1;
            for (Index v = 0; v < s.mesh.num_points(); ++v) {
                if (s.locked[v] && !corner[v] && r.constraint[v] == VertexConstraint::curve && r.curve_of_vertex[v] != invalid_index)
                    cs.set(v, r.curve_of_vertex[v]), ++n_slide;
            }
            s.feature_slide = std::move(cs);
        }
        s.feature_chains = chains_of(r);
        if (s.mesh.boundary.empty()) compute_boundary(s.mesh);
        st.message = fp_msg + std::to_string(undone) + " vertices put back (boundary contacts), " + std::to_string(n_freed) + " freed near poor hexes, " + std::to_string(n_locked) + " of " + std::to_string(n_feature) + " feature vertices locked (" + std::to_string(n_slide) + " sliding, " + std::to_string(n_forced) + " forced), " +
                     std::to_string(r.curves_preserved) + " of " + std::to_string(r.curves_found) + " curves" +
                     "; fit " + detail::general_number(seconds_fit, 3) + " s, chains " + detail::general_number(r.seconds_match, 3) +
                     " s, move " + detail::general_number(r.seconds_move, 3) + " s, quality " + detail::general_number(r.seconds_improve, 3) + " s";
    }
};

HEXGEN_NAMESPACE_END
