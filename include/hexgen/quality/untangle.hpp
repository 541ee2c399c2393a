// hexgen/quality/untangle.hpp
// Untangling: removes inverted hexes (a corner or centre Jacobian <= 0, or a degenerate hex) by moving
// the vertices of the inverted hexes (and, when that stalls, up to `rings` rings of neighbours).
//
//   template <class Surface>
//   UntangleReport untangle(HexMesh& mesh, const Surface& surface, const UntangleOptions& options = {});
//
// Input: a hex mesh (mesh.boundary is computed when empty), a surface projector (`closest_point(p).point`;
// detail::NoSurface keeps boundary vertices fixed). Output: mesh.points changed in place, topology untouched.
// Phases: 0 moves interior vertices only (keeps the surface fit), 1 also boundary vertices along the surface
// (tangent-plane step + re-projection), 2 (allow_off_surface) lets boundary vertices leave the surface by at
// most max_offset x the local edge length (reproject_boundary() tries to put them back later); each phase
// runs only while hexes are still inverted. All phases run first with the per-hex Jacobian scale, then (if
// needed) again with the per-vertex one (exactly concave).
// Method: local soft-min ascent of the nine unnormalised Jacobian samples of the incident hexes (each divided
// by the cube of its hex's mean edge length); a Jacobian sample is affine in the moving vertex, so the
// objective is nearly concave and the ascent rarely stalls in a false local optimum of one vertex. Vertices are updated colour by colour
// (deterministic on any thread count).
// The report says loudly what is left: inverted_remaining > 0 means the mesh still has inverted hexes.
#pragma once
#include <type_traits>
#include <vector>

#include "detail/smooth_common.hpp"

HEXGEN_NAMESPACE_BEGIN

struct UntangleOptions {
    int max_passes = 40;              ///< colour passes per phase (iteration budget)
    int rings = 3;                    ///< how many rings of neighbours may be added when progress stalls
    bool allow_off_surface = true;    ///< phase 2: boundary vertices may leave the surface (bounded)
    double max_offset = 0.25;         ///< phase 2 bound on the distance off the surface, x local edge length
    double temperature = 40.0;        ///< soft-min sharpness of the local objective
    int steps_per_visit = 8;          ///< ascent steps per vertex visit
    double clip = 0.05;               ///< Jacobian samples / l^3 above this do not count in the objective (and a
                                      ///< vertex whose samples all reach it stops): untangling aims at validity
    int threads = 0;                  ///< worker threads (<= 0: all hardware threads); results do not depend on it
    double max_seconds = 60.0;        ///< safety-net time budget (<= 0: none); normal runs stop on the pass budget
    std::vector<std::uint8_t> locked; ///< per vertex, 1 = never move (may be empty or shorter than the point count)
    const CurveSlide* slide = nullptr; ///< locked vertices it lists slide along their curve (curve_slide.hpp;
                                       ///< not in phase 0). Default none.
};

struct UntangleReport {
    Index inverted_before = 0;        ///< inverted (or degenerate) hexes on entry
    Index inverted_remaining = 0;     ///< inverted hexes on exit: > 0 means FAILURE to untangle
    Index hexes_untangled = 0;        ///< inverted_before - inverted_remaining (>= 0)
    Index vertices_moved = 0;         ///< distinct vertices moved
    Index off_surface_vertices = 0;   ///< boundary vertices left off the surface by phase 2
    int passes = 0;                   ///< colour passes run (all phases)
    bool time_budget_hit = false;     ///< stopped by max_seconds (results then depend on timing)
};

namespace detail {
/// Distance of boundary vertex v from the surface relative to its edge length is above tol.
template <class Surface>
inline bool is_off_surface(const LocalContext& ctx, const Surface& s, Index v, double tol = 1e-6) {
    const Point& x = ctx.m.points[v];
    return (surface_point(s, x) - x).norm() > tol * ctx.edge_length(v);
}
}  // namespace detail

/// Moves boundary vertices that are off the surface back onto it (or part of the way: 1, 1/2, 1/4) where the
/// minimum scaled Jacobian of the incident hexes stays >= min(its current value, floor). Returns how many
/// are still off it.
template <class Surface>
Index reproject_boundary(HexMesh& mesh, const Surface& surface, int threads = 0, const std::vector<std::uint8_t>& locked = {},
                         double floor = 0.2, const detail::SmoothTopology* topology = nullptr) {
    detail::ensure_boundary(mesh);
    std::optional<detail::SmoothTopology> own_topology;
    const detail::SmoothTopology& t = detail::use_topology(mesh, topology, own_topology);
    detail::LocalContext ctx{mesh, t};
    std::vector<Index> cand;
    for (Index v = 0; v < mesh.num_points(); ++v)
        if (t.on_boundary[v] && t.valence(v) > 0 && !(v < static_cast<Index>(locked.size()) && locked[v])) cand.push_back(v);
    std::vector<std::uint8_t> off(mesh.points.size(), 0), moved(mesh.points.size(), 0);
    parallel_for_dynamic(cand.size(), threads, [&](std::size_t i) { off[cand[i]] = detail::is_off_surface(ctx, surface, cand[i]); }, 64);
    std::vector<Index> offv;
    for (Index v : cand)
        if (off[v]) offv.push_back(v);
    if (offv.empty()) return 0;
    for (int round = 0; round < 4; ++round) {
        detail::color_pass(t, offv, threads, moved, [&](Index v) {
            const Point x = mesh.points[v];
            const double before = ctx.eval_plain(v, x).min;
            for (double lam : {1.0, 0.5, 0.25}) {
                const Point target = detail::surface_point(surface, x);
                const Point y = lam == 1.0 ? target : Point(x + lam * (target - x));
                const double after = ctx.eval_plain(v, y).min;
                if (after > 0.0 && after >= std::min(before, floor)) {
                    mesh.points[v] = y;
                    return lam == 1.0;
                }
            }
            return false;
        });
        std::vector<Index> still;
        for (Index v : offv)
            if (detail::is_off_surface(ctx, surface, v)) still.push_back(v);
        offv.swap(still);
        if (offv.empty()) break;
    }
    return static_cast<Index>(offv.size());
}

template <class Surface>
UntangleReport untangle(HexMesh& mesh, const Surface& surface, const UntangleOptions& opt = {},
                        const detail::SmoothTopology* topology = nullptr) {
    UntangleReport r;
    detail::ensure_boundary(mesh);
    std::optional<detail::SmoothTopology> own_topology;
    const detail::SmoothTopology& t = detail::use_topology(mesh, topology, own_topology);
    detail::LocalContext ctx{mesh, t};
    const detail::Deadline deadline = detail::Deadline::in_seconds(opt.max_seconds);
    std::vector<double> q;
    detail::all_hex_quality(mesh, q, opt.threads);
    std::vector<Index> inverted;
    for (Index h = 0; h < mesh.num_hexes(); ++h)
        if (q[h] <= 0.0) inverted.push_back(h);
    r.inverted_before = static_cast<Index>(inverted.size());
    if (inverted.empty()) return r;

    constexpr bool has_surface = !std::is_same_v<Surface, detail::NoSurface>;
    std::vector<detail::VertexMode> mode = detail::vertex_modes(mesh, t, opt.locked, has_surface, opt.slide);
    ctx.slide = opt.slide;
    std::vector<std::uint8_t> moved(mesh.points.size(), 0), mark;
    detail::LocalOptParams lp;
    lp.temperature = opt.temperature;
    lp.max_steps = opt.steps_per_visit;
    lp.max_offset = opt.max_offset;
    lp.clip = opt.clip;
    lp.untangle = true;

    auto refresh = [&](const std::vector<Index>& verts) {
        // re-evaluate the hexes touched by the given vertices, then rebuild the inverted list
        std::vector<Index> hs;
        std::vector<std::uint8_t> hm(mesh.hexes.size(), 0);
        for (Index v : verts)
            for (Index k = t.v2h_offset[v]; k < t.v2h_offset[v + 1]; ++k)
                if (!hm[t.v2h[k]]) {
                    hm[t.v2h[k]] = 1;
                    hs.push_back(t.v2h[k]);
                }
        parallel_for(hs.size(), opt.threads, [&](std::size_t i) { q[hs[i]] = detail::hex_min_quality(mesh.corners(hs[i])); }, 1024);
        std::vector<Index> inv;
        for (Index h : inverted)
            if (q[h] <= 0.0) inv.push_back(h);
        for (Index h : hs)
            if (q[h] <= 0.0) inv.push_back(h);
        std::sort(inv.begin(), inv.end());
        inv.erase(std::unique(inv.begin(), inv.end()), inv.end());
        inverted.swap(inv);
    };

    std::vector<Index> off_candidates;
    // phase 0: boundary vertices fixed (keeps the surface fit); 1: on the surface; 2: off it, bounded.
    // The phases run with the per-hex Jacobian scale, then once more with the per-vertex one if needed.
    const int surface_phases = !has_surface ? 1 : opt.allow_off_surface ? 3 : 2;
    const int phases = 2 * surface_phases;
    const std::vector<detail::VertexMode> base_mode = mode;
    for (int run = 0; run < phases && !inverted.empty(); ++run) {
        const int phase = run % surface_phases;
        lp.per_hex_scale = run < surface_phases;
        for (std::size_t i = 0; i < mode.size(); ++i)
            if (base_mode[i] == detail::VertexMode::on_surface)
                mode[i] = phase == 0 ? detail::VertexMode::fixed : phase == 1 ? detail::VertexMode::on_surface : detail::VertexMode::near_surface;
            else if (base_mode[i] == detail::VertexMode::on_curve)
                mode[i] = phase == 0 ? detail::VertexMode::fixed : detail::VertexMode::on_curve;
        int rings = 0;
        Index best = static_cast<Index>(inverted.size());
        int stall = 0;
        for (int pass = 0; pass < opt.max_passes && !inverted.empty(); ++pass) {
            if (deadline.passed()) {
                r.time_budget_hit = true;
                break;
            }
            std::vector<Index> active = detail::vertices_of_hexes(mesh, inverted, mark);
            for (int k = 0; k < rings; ++k) active = detail::dilate(mesh, t, active);
            std::vector<std::uint8_t> pass_moved(mesh.points.size(), 0);
            const Index n = detail::color_pass(t, active, opt.threads, pass_moved,
                                               [&](Index v) { return ctx.optimize_vertex(surface, v, mode[v], lp); });
            ++r.passes;
            for (Index v : active)
                if (pass_moved[v]) {
                    moved[v] = 1;
                    if (phase == 2 && t.on_boundary[v]) off_candidates.push_back(v);
                }
            refresh(active);
            const Index now = static_cast<Index>(inverted.size());
            if (now < best) {
                best = now;
                stall = 0;
            } else if (++stall >= 2 || n == 0) {
                if (rings >= opt.rings) break;
                ++rings;
                stall = 0;
            }
        }
        if (r.time_budget_hit) break;
    }
    r.inverted_remaining = static_cast<Index>(inverted.size());
    r.hexes_untangled = std::max<Index>(0, r.inverted_before - r.inverted_remaining);
    for (std::uint8_t b : moved) r.vertices_moved += b;
    std::sort(off_candidates.begin(), off_candidates.end());
    off_candidates.erase(std::unique(off_candidates.begin(), off_candidates.end()), off_candidates.end());
    for (Index v : off_candidates)
        if (detail::is_off_surface(ctx, surface, v)) ++r.off_surface_vertices;
    return r;
}

HEXGEN_NAMESPACE_END
