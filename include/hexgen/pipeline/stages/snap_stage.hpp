// hexgen/pipeline/stages/snap_stage.hpp
// SnapStage: boundary vertices left off the surface are moved onto it where the hexes allow.
#pragma once
#include <algorithm>
#include <string>
#include <vector>

#include "../../boundary/boundary_contacts.hpp"
#include "../../boundary/buffer_layer.hpp"
#include "../../boundary/surface_reach.hpp"
#include "../../quality/scaled_jacobian.hpp"
#include "../../quality/untangle.hpp"
#include "../pipeline_state.hpp"

HEXGEN_NAMESPACE_BEGIN

/// Moves boundary vertices left off the surface (by the folding guard or the smoothing) onto it where the
/// hexes allow (boundary/buffer_layer.hpp, snap_to_surface), then separates boundary sheets that touch
/// (boundary/boundary_contacts.hpp): a snapped vertex goes back where it was, others move into their hexes.
struct SnapStage {
    /// Separate touching boundary sheets after the snap (hanging nodes where thin parts or concave creases
    /// let two sheets project onto one spot; measured: part.off 25, lever.stl 81 hanging nodes with the
    /// thin-part band, which sent both back to the coarse mesh). Default on.
    bool separate_contacts = true;
    SeparateContactsOptions contacts{};  ///< threads are taken from MeshOptions
    /// After the snap, move boundary vertices still off the surface onto it and pull boundary vertices onto
    /// input vertices the boundary does not reach (convex corners, tips of thin parts;
    /// boundary/surface_reach.hpp, with neighbours relaxed where a move alone fails), keeping every touched hex above
    /// min(its value, reach.min_scaled_jacobian). Not with sharp features (their vertices are placed by the
    /// feature stages). Default on.
    bool reach_corners = true;
    ReachOptions reach{};  ///< threads are taken from MeshOptions
    /// The snap may take no hex below min(its value before, 0.3): the stage runs after the smoothing and
    /// must not undo it (measured with the old 0.05 floor: bunny 0.157 -> 0.050, spot 0.283 -> 0.057).
    SnapOptions snap = [] {
        SnapOptions o;
        o.min_scaled_jacobian = 0.3;
        return o;
    }();
    /// After the smoothing, the snap's floor is max(snap.min_scaled_jacobian, the smoothed mesh's minimum), as
    /// in the reach step: the snap may not undo what the smoothing raised above 0.3 (measured with the patch
    /// step's larger offset: bunny smoothed to 0.338, the snap took it back to 0.300). Default on.
    bool keep_smoothed_minimum = true;
    /// ... except for vertices left farther than this x the mesh's diagonal off the surface: a second snap
    /// moves those with the plain floor (measured without it: joint kept 0.365 but its Hausdorff rose 0.78% ->
    /// 0.95% of the diagonal; with 0.004, the reach step's distance, bunny, spot and joint all fell back to
    /// 0.301). Default 0.008 (below the 1% fidelity target); 0: off.
    double far_fraction = 0.008;
    /// Vertices the guarded snap could not move: move them all onto the surface anyway and untangle the
    /// hexes that fold (interior vertices move; boundary vertices only along the surface); the vertices of
    /// hexes still inverted afterwards go back where they were. Default off (measured on bunny, spot,
    /// fandisk: every vertex ends on the surface, but min SJ drops from 0.05 to 0.002 and the Hausdorff
    /// distance, dominated by unresolved thin parts and sharp edges, barely changes).
    bool force = false;
    /// The forced move and the untangling; returns the boundary vertices still off the surface.
    template <class Surface>
    static Index force_onto_surface(HexMesh& mesh, const Surface& surface, int threads) {
        const double tol = 1e-6 * mesh.bounding_box().diagonal();
        const std::vector<Point> saved = mesh.points;
        std::vector<Index> bv;
        for (const auto& q : mesh.boundary)
            for (Index v : q.nodes) bv.push_back(v);
        std::sort(bv.begin(), bv.end());
        bv.erase(std::unique(bv.begin(), bv.end()), bv.end());
        for (Index v : bv) mesh.points[v] = surface.closest_point(saved[v]).point;
        UntangleOptions uo;
        uo.allow_off_surface = false;
        uo.threads = threads;
        uo.max_seconds = 20;
        UntangleReport ur = untangle(mesh, surface, uo);
        for (int it = 0; it < 4 && ur.inverted_remaining > 0; ++it) {
            // put the vertices of the hexes still inverted back (their old positions were valid)
            for (Index h = 0; h < mesh.num_hexes(); ++h) {
                const HexJacobian J = hex_jacobian(mesh.corners(h));
                if (J.degenerate || !(J.scaled_jacobian > 0))
                    for (Index v : mesh.hexes[h]) mesh.points[v] = saved[v];
            }
            ur.inverted_remaining = 0;
            for (Index h = 0; h < mesh.num_hexes(); ++h) {
                const HexJacobian J = hex_jacobian(mesh.corners(h));
                ur.inverted_remaining += J.degenerate || !(J.scaled_jacobian > 0);
            }
        }
        if (ur.inverted_remaining > 0) mesh.points = saved;
        Index left = 0;
        for (Index v : bv) left += (surface.closest_point(mesh.points[v]).point - mesh.points[v]).norm() > tol;
        return left;
    }
    static const char* name() { return "snap"; }
    static MeshStage completes() { return MeshStage::final; }
    static bool is_prefix() { return false; }
    template <class State>
    void run(State& s, StageReport& st) const {
        st.cells = s.mesh.hexes.size();
        const std::vector<Point> before = s.mesh.points;
        if (s.report.smoothing_ran && s.report.smoothing.off_surface_vertices == 0) {
            st.message = "skipped: the smoothing left every boundary vertex on the surface";
            pull(s, st);
            separate(s, st, before);
            return;
        }
        SnapOptions so = snap;
        const bool keep = keep_smoothed_minimum && s.report.smoothing_ran && !s.report.smoothing.steps.empty() &&
                          s.report.smoothing.steps.back().min > so.min_scaled_jacobian;
        if (keep) so.min_scaled_jacobian = s.report.smoothing.steps.back().min;
        so.threads = s.options.threads;
        SnapReport r = snap_to_surface(s.mesh, *s.index, so);
        if (keep && r.off_after > 0 && far_fraction > 0) {  // the far ones with the plain floor
            SnapOptions far = snap;
            far.threads = s.options.threads;
            far.tolerance = far_fraction * s.mesh.bounding_box().diagonal();
            const SnapReport r2 = snap_to_surface(s.mesh, *s.index, far);
            r.snapped += r2.snapped;
            r.dragged += r2.dragged;
            st.message = "far pass: " + std::to_string(r2.snapped) + " snapped; ";
        }
        st.message += std::to_string(r.off_before) + " boundary vertices off the surface, " + std::to_string(r.snapped) +
                     " snapped (" + std::to_string(r.dragged) + " with interior neighbours dragged), " +
                     std::to_string(r.off_after) + " left";
        if (r.off_after > 0 && force) {
            const Index left = force_onto_surface(s.mesh, *s.index, s.options.threads);
            st.message += "; forced with untangling: " + std::to_string(left) + " left";
        }
        pull(s, st);
        separate(s, st, before);
    }
    template <class State>
    void pull(State& s, StageReport& st) const {
        if (!reach_corners || s.options.features.mode != MeshOptions::Features::Mode::none) return;
        ReachOptions ro = reach;
        ro.threads = s.options.threads;
        const ReachReport r = reach_surface_points(s.mesh, *s.index, ro);
        if (r.off_before > 0)
            st.message += "; settle: " + std::to_string(r.off_before) + " boundary vertices off the surface, " +
                          std::to_string(r.settled) + " moves, " + std::to_string(r.off_after) + " left, farthest " +
                          detail::general_number(r.off_distance_before, 4) + " -> " + detail::general_number(r.off_distance_after, 4);
        if (r.relaxed > 0) st.message += "; " + std::to_string(r.relaxed) + " moves with relaxed neighbours";
        if (r.far_before == 0) return;
        st.message += "; reach: " + std::to_string(r.far_before) + " input vertices not reached, " + std::to_string(r.moves) +
                      " moves (" + std::to_string(r.dragged) + " dragged), " + std::to_string(r.far_after) + " left, farthest " +
                      detail::general_number(r.max_distance_before, 4) + " -> " + detail::general_number(r.max_distance_after, 4);
    }
    template <class State>
    void separate(State& s, StageReport& st, const std::vector<Point>& before) const {
        if (!separate_contacts) return;
        SeparateContactsOptions co = contacts;
        co.threads = s.options.threads;
        const SeparateContactsReport c = separate_boundary_contacts(s.mesh, &before, co);
        if (c.contacts_before == 0) return;
        st.message += "; boundary contacts " + std::to_string(c.contacts_before) + ": " + std::to_string(c.reverted) +
                      " moved back, " + std::to_string(c.pushed) + " moved inward, " + std::to_string(c.contacts_after) + " left";
        if (c.contacts_after > 0)
            s.report.warnings.push_back(std::to_string(c.contacts_after) + " boundary vertices still touch another boundary sheet");
    }
};

HEXGEN_NAMESPACE_END
