// hexgen/quality/surface_fit.hpp
// Surface fit before smoothing: puts every boundary vertex on the surface, then untangles what that folds.
//
//   template <class Surface>
//   SurfaceFitReport fit_boundary_to_surface(HexMesh& mesh, const Surface& surface, const SurfaceFitOptions& = {});
//
// Input: a hex mesh (mesh.boundary computed when empty) whose boundary vertices lie on or near the surface,
// e.g. the core + buffer layer after a guarded projection that left some vertices short of the surface;
// `surface` is a projector with `closest_point(p).point` (hexgen::SurfaceIndex).
// Output, in place: every unlocked boundary vertex off the surface is moved to its closest surface point;
// untangle() (interior vertices free, boundary vertices sliding on the surface, never off it) removes the
// inverted hexes this makes (and may repair some that were inverted on entry). Where hexes that were valid on
// entry stay inverted, their vertices go back to their positions on entry (a few rounds); if such hexes still
// remain, the whole mesh is restored (reverted). So the fit never inverts a hex that was valid on entry.
// Why: a boundary vertex held off the surface by a quality guard keeps its buffer hex flat against its
// neighbours (measured on sphere.off: 240 vertices held off, worst buffer hexes 0.03) and its distance to the
// surface is the Hausdorff error; on the surface, the optimisation can slide it to a good position instead.
#pragma once
#include <chrono>
#include <cstdint>
#include <vector>

#include "detail/smooth_common.hpp"
#include "untangle.hpp"

HEXGEN_NAMESPACE_BEGIN

struct SurfaceFitOptions {
    double tolerance = 1e-6;           ///< "on the surface": distance <= tolerance x the local edge length
    int restore_rounds = 4;            ///< rounds of putting back the vertices of hexes still inverted
    UntangleOptions untangle = [] {    ///< untangling budgets (allow_off_surface, threads, locked set from here):
        UntangleOptions o;             ///< 12 passes a phase, 1 ring (the fit is undone where it cannot untangle)
        o.max_passes = 12;
        o.rings = 1;
        return o;
    }();
    std::vector<std::uint8_t> locked;  ///< per vertex, 1 = never move (may be shorter than the point count)
    int threads = 0;                   ///< worker threads (<= 0: all hardware threads); results do not depend on it
    double max_seconds = 10.0;         ///< safety-net time budget of the untangling (<= 0: none)
};

struct SurfaceFitReport {
    Index off_before = 0;               ///< unlocked boundary vertices off the surface on entry
    Index off_after = 0;                ///< ... on exit (restored ones)
    Index inverted_before = 0;          ///< inverted hexes on entry
    Index inverted_after_projection = 0;///< inverted hexes right after the projection
    Index inverted_after = 0;           ///< inverted hexes on exit (<= inverted_before)
    Index vertices_restored = 0;        ///< vertices put back because their hexes stayed inverted
    bool reverted = false;              ///< the whole mesh was restored
    bool time_budget_hit = false;       ///< the untangling stopped on its time budget
    double seconds = 0.0;               ///< wall time
};

namespace detail {
inline Index count_inverted(const HexMesh& m, std::vector<double>& q, int threads) {
    all_hex_quality(m, q, threads);
    Index n = 0;
    for (double x : q) n += x <= 0.0;
    return n;
}
}  // namespace detail

template <class Surface>
SurfaceFitReport fit_boundary_to_surface(HexMesh& mesh, const Surface& surface, const SurfaceFitOptions& opt = {},
                                         const detail::SmoothTopology* topology = nullptr) {
    const auto t0 = std::chrono::steady_clock::now();
    SurfaceFitReport r;
    detail::ensure_boundary(mesh);
    if (mesh.hexes.empty()) return r;
    std::optional<detail::SmoothTopology> own_topology;
    const detail::SmoothTopology& t = detail::use_topology(mesh, topology, own_topology);
    detail::LocalContext ctx{mesh, t};
    std::vector<double> q;
    r.inverted_before = detail::count_inverted(mesh, q, opt.threads);
    std::vector<std::uint8_t> was_inverted(mesh.hexes.size(), 0);
    for (std::size_t h = 0; h < q.size(); ++h) was_inverted[h] = q[h] <= 0.0;
    auto is_locked = [&](Index v) { return v < static_cast<Index>(opt.locked.size()) && opt.locked[v]; };
    std::vector<Index> off;
    std::vector<Point> off_target;  // their closest surface points
    {
        // the candidates' closest points in one batch (the same points as is_off_surface's single queries)
        std::vector<Index> cand;
        std::vector<Point> at, on;
        for (Index v = 0; v < mesh.num_points(); ++v)
            if (t.on_boundary[v] && t.valence(v) > 0 && !is_locked(v)) {
                cand.push_back(v);
                at.push_back(mesh.points[v]);
            }
        detail::surface_points(surface, at, on, opt.threads);
        std::vector<std::uint8_t> flag(cand.size(), 0);
        parallel_for(cand.size(), opt.threads, [&](std::size_t i) {
            flag[i] = (on[i] - at[i]).norm() > opt.tolerance * ctx.edge_length(cand[i]);
        }, 1024);
        for (std::size_t i = 0; i < cand.size(); ++i)
            if (flag[i]) {
                off.push_back(cand[i]);
                off_target.push_back(on[i]);
            }
    }
    r.off_before = static_cast<Index>(off.size());
    if (off.empty()) {
        r.inverted_after = r.inverted_before;
        return r;
    }
    const std::vector<Point> saved = mesh.points;
    for (std::size_t i = 0; i < off.size(); ++i) mesh.points[off[i]] = off_target[i];
    r.inverted_after_projection = detail::count_inverted(mesh, q, opt.threads);
    Index inv = r.inverted_after_projection;
    if (inv > 0) {
        UntangleOptions uo = opt.untangle;
        uo.allow_off_surface = false;
        uo.threads = opt.threads;
        uo.locked = opt.locked;
        uo.max_seconds = opt.max_seconds;
        const UntangleReport ur = untangle(mesh, surface, uo, &t);
        r.time_budget_hit = ur.time_budget_hit;
        inv = detail::count_inverted(mesh, q, opt.threads);
        // hexes inverted now that were valid on entry: put their vertices back (a few rounds)
        auto newly_inverted = [&]() {
            Index n = 0;
            for (Index h = 0; h < mesh.num_hexes(); ++h) n += q[h] <= 0.0 && !was_inverted[h];
            return n;
        };
        std::vector<std::uint8_t> restored(mesh.points.size(), 0);
        Index fresh = newly_inverted();
        for (int round = 0; round < opt.restore_rounds && fresh > 0; ++round) {
            for (Index h = 0; h < mesh.num_hexes(); ++h)
                if (q[h] <= 0.0 && !was_inverted[h])
                    for (Index v : mesh.hexes[h])
                        if (mesh.points[v] != saved[v]) {
                            mesh.points[v] = saved[v];
                            restored[v] = 1;
                        }
            inv = detail::count_inverted(mesh, q, opt.threads);
            fresh = newly_inverted();
        }
        for (std::uint8_t b : restored) r.vertices_restored += b;
        if (fresh > 0 || inv > r.inverted_before) {
            mesh.points = saved;
            r.reverted = true;
            inv = r.inverted_before;
        }
    }
    r.inverted_after = inv;
    for (Index v : off) r.off_after += detail::is_off_surface(ctx, surface, v, opt.tolerance);
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
}

HEXGEN_NAMESPACE_END
