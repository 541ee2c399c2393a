// hexgen/boundary/surface_reach.hpp
// Reach after smoothing: the mesh boundary, projected and smoothed, does not reach the convex corners of
// the input and the tips of parts thinner than the cells (tetrahedron corners, ear tips): no boundary
// vertex was ever near them. reach_surface_points pulls boundary vertices onto such input points.
//
//   reach_surface_points(mesh, surface, options) -> ReachReport
//
// Each round indexes the current boundary quads, measures every input vertex (of a used triangle) against
// them, and takes the ones farther than max(reach_factor x the mean edge of the nearest quad,
// min_relative_distance x the input's diagonal), farthest first, at most one per boundary quad (and its
// neighbours) per round. For such a point s, the corners of its nearest quad are tried, nearest first: the
// corner moves onto s, or onto the surface at 1/2 or 1/4 of the way, alone or with its interior edge
// neighbours dragged along by drag_fraction of the move (the buffer hex under it keeps its height); a move
// is accepted when it brings the corner closer to s and every hex touched keeps a scaled Jacobian above
// min(its worst before, max(min_scaled_jacobian, the mesh's minimum on entry)) and stays non-degenerate. Moved boundary vertices end on the
// surface (s, or a closest point). When neither the plain nor the dragged move passes, the interior edge
// neighbours are relaxed (relax_sweeps of a pattern search maximising the worst hex around them and the
// corner) and the move is taken when that lifts the worst hex of the neighbourhood above the same bound
// (the mesh minimum never drops). Rounds repeat until
// nothing moves or `rounds` is reached.
//
// Before that (settle_rounds), boundary vertices left farther than min_relative_distance x the diagonal off
// the surface (the guarded snap keeps the ones whose hexes would fold; measured: on fandisk, fertility,
// part, joint, igea, pinion, anchor_dense and spot such vertices, not unreached input points, decide the
// Hausdorff distance) get the same moves towards their closest point (all of the way, then half of it),
// farthest first, one per boundary neighbourhood per round. The caller
// should separate boundary contacts afterwards (boundary_contacts.hpp): a pulled vertex may land on
// another sheet of a thin part.
#pragma once
#include <algorithm>
#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "../core/hex_mesh.hpp"
#include "../geometry/surface_index.hpp"
#include "../quality/scaled_jacobian.hpp"
#include "detail/hex_adjacency.hpp"

HEXGEN_NAMESPACE_BEGIN

struct ReachOptions {
    int rounds = 12;                    ///< rounds of measure-and-move. Default 12; 0: off.
    /// An input vertex is "not reached" when farther from the boundary than this x the mean edge of its
    /// nearest boundary quad ... Default 0.5.
    double reach_factor = 0.5;
    /// ... and farther than this x the input's bounding-box diagonal. Default 0.004.
    double min_relative_distance = 0.004;
    /// Hexes touched by a move keep a scaled Jacobian above min(their worst before, this). Default 0.3.
    double min_scaled_jacobian = 0.3;
    /// The floor above is raised to the mesh's minimum scaled Jacobian on entry, so the reach never lowers
    /// the mesh's minimum (measured with the plain 0.3 floor: tetrahedron min SJ 0.516 -> 0.307 for a
    /// Hausdorff distance 7.08% -> 6.79% of the diagonal). Default true.
    bool keep_mesh_minimum = true;
    /// Interior edge neighbours follow a dragged move by this fraction. Default 0.5; 0: never drag.
    double drag_fraction = 0.5;
    int threads = 1;  ///< threads for the index and the closest points. Default 1.
    /// Sweeps of the pattern search that relaxes the interior edge neighbours of a moved corner when the
    /// plain and dragged moves fail (steps 1/4, 1/8, ... of the move's length along the axes, each kept
    /// when it raises the worst hex around them). Default 4; 0: no relaxation.
    int relax_sweeps = 4;
    /// The relaxation also moves the boundary edge neighbours of the corner, along the surface (each
    /// step followed by a closest-point projection). Default true.
    bool relax_boundary = true;
    /// Rings of interior vertices around the corner the relaxation moves (1: its interior edge
    /// neighbours). Default 1 (measured with 2 in the pipeline: bunny 4.36% -> 4.01%, armadillo 4.65% ->
    /// 3.82% of the diagonal, but hook.stl's thin-part mesh got 2 coincident vertices and part.off's
    /// minimum fell 0.137 -> 0.099 after the contact separation).
    int relax_rings = 1;
    /// Rounds moving boundary vertices left off the surface onto it (see the header comment). Default 6;
    /// 0: off.
    int settle_rounds = 6;
};

struct ReachReport {
    Index far_before = 0;  ///< input vertices not reached on entry
    Index moves = 0;       ///< accepted moves
    Index dragged = 0;     ///< ... of them with interior neighbours dragged along
    Index far_after = 0;   ///< input vertices still not reached
    double max_distance_before = 0;  ///< farthest input vertex from the boundary, on entry (world units)
    double max_distance_after = 0;   ///< ... on exit
    Index relaxed = 0;               ///< accepted moves (reach and settle) that needed the relaxation
    Index off_before = 0;            ///< boundary vertices off the surface (settle_rounds), on entry
    Index settled = 0;               ///< settle moves accepted
    Index off_after = 0;             ///< boundary vertices still off the surface
    double off_distance_before = 0;  ///< farthest boundary vertex from the surface, on entry (world units)
    double off_distance_after = 0;   ///< ... on exit
};

/// Pulls boundary vertices onto the input points they do not reach (see the header comment).
inline ReachReport reach_surface_points(HexMesh& mesh, const SurfaceIndex& surface, const ReachOptions& opt = {}) {
    ReachReport r;
    if (mesh.hexes.empty() || (opt.rounds <= 0 && opt.settle_rounds <= 0)) return r;
    if (mesh.boundary.empty()) compute_boundary(mesh);
    const SurfaceMesh& S = surface.surface();
    std::vector<Point> samples;
    {
        std::vector<std::uint8_t> used(S.points.size(), 0);
        for (Index t = 0; t < S.num_triangles(); ++t)
            if (surface.uses_triangle(t))
                for (Index v : S.triangles[t]) used[v] = 1;
        for (std::size_t v = 0; v < S.points.size(); ++v)
            if (used[v]) samples.push_back(S.points[v]);
    }
    if (samples.empty()) return r;
    const double abs_min = opt.min_relative_distance * surface.diagonal();
    const std::size_t nq = mesh.boundary.size();
    auto mean_edge = [&](const Quad& q) {
        double e = 0;
        for (int j = 0; j < 4; ++j) e += (mesh.points[q[j]] - mesh.points[q[(j + 1) % 4]]).norm();
        return 0.25 * e;
    };
    std::vector<ClosestPoint> cp(samples.size());
    std::vector<std::uint8_t> quad_done(nq, 0);
    std::vector<Index> inner;
    std::vector<Point> saved;
    // the boundary's vertices, numbered in index order (the index is built over them only: the same triangles, in
    // the same order, so the same closest points as over all mesh points)
    std::vector<Index> bnd_vertices, local(mesh.points.size(), invalid_index);
    for (const auto& q : mesh.boundary)
        for (Index v : q.nodes) local[v] = 0;
    for (Index v = 0; v < mesh.num_points(); ++v)
        if (local[v] == 0) {
            local[v] = static_cast<Index>(bnd_vertices.size());
            bnd_vertices.push_back(v);
        }
    auto measure = [&](std::vector<std::pair<double, std::size_t>>& far, double& maxd) {
        SurfaceMesh bs;
        bs.points.resize(bnd_vertices.size());
        for (std::size_t i = 0; i < bnd_vertices.size(); ++i) bs.points[i] = mesh.points[bnd_vertices[i]];
        bs.triangles.reserve(2 * nq);
        for (const auto& bq : mesh.boundary) {
            const Quad& q = bq.nodes;
            bs.triangles.push_back({local[q[0]], local[q[1]], local[q[2]]});
            bs.triangles.push_back({local[q[0]], local[q[2]], local[q[3]]});
        }
        const SurfaceIndex bidx(bs, {.repair_orientation = false, .threads = opt.threads, .closest_only = true});
        bidx.closest_points(samples, cp, opt.threads);
        far.clear();
        maxd = 0;
        for (std::size_t k = 0; k < samples.size(); ++k) {
            if (cp[k].triangle < 0) continue;
            maxd = std::max(maxd, cp[k].distance);
            const Quad& q = mesh.boundary[static_cast<std::size_t>(cp[k].triangle) / 2].nodes;
            if (cp[k].distance > std::max(abs_min, opt.reach_factor * mean_edge(q))) far.emplace_back(cp[k].distance, k);
        }
        std::sort(far.begin(), far.end(), [](const auto& a, const auto& b) { return a.first > b.first || (a.first == b.first && a.second < b.second); });
    };
    // the quality floor (the mesh minimum), vertex -> hexes, boundary flags and boundary vertex -> quads: built
    // once, before the first move (a mesh with nothing to settle or reach never pays for them)
    double floor = opt.min_scaled_jacobian;
    detail::VertexHexes vh;
    std::vector<std::uint8_t> on_boundary;
    std::vector<Index> qoff, qadj;
    bool prepared = false;
    auto prepare = [&] {
        if (prepared) return;
        prepared = true;
        if (opt.keep_mesh_minimum) {
            std::vector<double> sj(mesh.hexes.size());
            parallel_for(mesh.hexes.size(), opt.threads, [&](std::size_t h) {
                const HexJacobian J = hex_jacobian(mesh.corners(static_cast<Index>(h)));
                sj[h] = J.degenerate ? -1.0 : J.scaled_jacobian;
            }, 4096);
            double mesh_min = 1;
            for (double x : sj) mesh_min = std::min(mesh_min, x);
            floor = std::max(floor, mesh_min);
        }
        vh = detail::vertex_hexes(mesh, opt.threads);
        on_boundary.assign(mesh.points.size(), 0);
        for (const auto& q : mesh.boundary)
            for (Index v : q.nodes) on_boundary[v] = 1;
        // boundary vertex -> boundary quads
        qoff.assign(mesh.points.size() + 1, 0);
        qadj.assign(4 * nq, 0);
        for (const auto& q : mesh.boundary)
            for (Index v : q.nodes) ++qoff[v + 1];
        for (std::size_t i = 1; i < qoff.size(); ++i) qoff[i] += qoff[i - 1];
        {
            std::vector<Index> fill(qoff.begin(), qoff.end() - 1);
            for (std::size_t qi = 0; qi < nq; ++qi)
                for (Index v : mesh.boundary[qi].nodes) qadj[fill[v]++] = static_cast<Index>(qi);
        }
    };
    auto worst_around = [&](Index v) { return detail::worst_scaled_jacobian_around(mesh, vh, v); };
    // the hexes around v and its interior edge neighbours, for the relaxation
    std::vector<Index> hset, bnb, ring_nb, outer;
    std::vector<std::uint32_t> hmark(mesh.hexes.size(), 0);
    std::uint32_t stamp = 0;
    auto worst_of = [&](const std::vector<Index>& hs) {
        double w = 1;
        for (Index h : hs) {
            const HexJacobian J = hex_jacobian(mesh.corners(h));
            w = std::min(w, J.degenerate ? -1.0 : J.scaled_jacobian);
            if (w < -0.5) break;
        }
        return w;
    };
    // Pattern search over the vertices `inner` (v's interior edge neighbours, then its boundary edge
    // neighbours, which stay on the surface; v stays where it is): raises the worst hex of hset; stops as
    // soon as it exceeds `need`. Returns that worst value.
    auto relax = [&](double step, double need) {
        double best = worst_of(hset);
        for (int sweep = 0; sweep < opt.relax_sweeps && !(best > need); ++sweep, step *= 0.5)
            for (Index w : inner) {
                const bool slide = on_boundary[w] != 0;
                // the closest surface point of w where it stands: the sheet its trial steps must stay on
                ClosestPoint c0 = slide ? surface.closest_point(mesh.points[w]) : ClosestPoint{};
                for (int axis = 0; axis < 3 && !(best > need); ++axis)
                    for (double sgn : {1.0, -1.0}) {
                        const Point keep = mesh.points[w];
                        mesh.points[w][axis] += sgn * step;
                        if (slide) {
                            // along the surface, never across a crease or onto another sheet
                            const ClosestPoint c = surface.closest_point(mesh.points[w]);
                            if (c.triangle == invalid_index || c0.triangle == invalid_index ||
                                !(surface.triangle_normal(c.triangle).dot(surface.triangle_normal(c0.triangle)) > 0.5)) {
                                mesh.points[w] = keep;
                                continue;
                            }
                            mesh.points[w] = c.point;
                        }
                        const double val = worst_of(hset);
                        if (val > best) {
                            best = val;
                            if (slide) c0 = surface.closest_point(mesh.points[w]);
                            break;
                        }
                        mesh.points[w] = keep;
                    }
                if (best > need) break;
            }
        return best;
    };
    // Moves boundary vertex v to x: alone, with its interior edge neighbours dragged, or with them relaxed;
    // every hex touched stays above min(its worst before, floor). Restores everything on failure.
    auto try_move = [&](Index v, const Point& x) {
        const Point old = mesh.points[v];
        const double need = std::min(worst_around(v), floor);
        detail::interior_edge_neighbours(mesh, vh, on_boundary, v, inner);
        double need_all = need;
        for (Index w : inner) need_all = std::min(need_all, std::min(worst_around(w), floor));
        saved.clear();
        for (Index w : inner) saved.push_back(mesh.points[w]);
        // the boundary edge neighbours of v (relaxed along the surface) and the worst hex around them
        bnb.clear();
        if (opt.relax_sweeps > 0 && opt.relax_boundary)
            for (Index j = qoff[v]; j < qoff[v + 1]; ++j) {
                const Quad& q = mesh.boundary[qadj[j]].nodes;
                const int k = static_cast<int>(std::find(q.begin(), q.end(), v) - q.begin());
                for (int e : {1, 3}) bnb.push_back(q[(k + e) % 4]);
            }
        std::sort(bnb.begin(), bnb.end());
        bnb.erase(std::unique(bnb.begin(), bnb.end()), bnb.end());
        double need_relax = need_all;
        for (Index w : bnb) need_relax = std::min(need_relax, std::min(worst_around(w), floor));
        // further rings of interior vertices (relax_rings), and the worst hex around them
        outer.clear();
        if (opt.relax_sweeps > 0 && opt.relax_rings > 1) {
            std::size_t from = 0;
            std::vector<Index> front(inner.begin(), inner.end());
            for (int ring = 1; ring < opt.relax_rings; ++ring) {
                const std::size_t n0 = front.size();
                for (std::size_t i = from; i < n0; ++i) {
                    detail::interior_edge_neighbours(mesh, vh, on_boundary, front[i], ring_nb);
                    for (Index u : ring_nb)
                        if (std::find(front.begin(), front.end(), u) == front.end()) {
                            front.push_back(u);
                            outer.push_back(u);
                            need_relax = std::min(need_relax, std::min(worst_around(u), floor));
                        }
                }
                from = n0;
            }
        }
        mesh.points[v] = x;
        if (worst_around(v) > need) return true;
        if (opt.drag_fraction > 0 && !inner.empty()) {
            const Vec3 dv = x - old;
            for (Index w : inner) mesh.points[w] += opt.drag_fraction * dv;
            double after = worst_around(v);
            for (Index w : inner) after = std::min(after, worst_around(w));
            if (after > need_all) {
                ++r.dragged;
                return true;
            }
            if (opt.relax_sweeps > 0) {
                // the boundary edge neighbours of v relax too (along the surface)
                const std::size_t ni = inner.size();
                for (Index w : bnb) {
                    inner.push_back(w);
                    saved.push_back(mesh.points[w]);
                }
                for (Index w : outer) {
                    inner.push_back(w);
                    saved.push_back(mesh.points[w]);
                }
                ++stamp;
                hset.clear();
                for (Index u : inner)
                    for (Index h : vh.of(u))
                        if (hmark[h] != stamp) {
                            hmark[h] = stamp;
                            hset.push_back(h);
                        }
                for (Index h : vh.of(v))
                    if (hmark[h] != stamp) {
                        hmark[h] = stamp;
                        hset.push_back(h);
                    }
                if (relax(0.25 * (x - old).norm(), need_relax) > need_relax) {
                    ++r.relaxed;
                    return true;
                }
                for (std::size_t i = ni; i < inner.size(); ++i) mesh.points[inner[i]] = saved[i];
                inner.resize(ni);
                saved.resize(ni);
            }
            for (std::size_t i = 0; i < inner.size(); ++i) mesh.points[inner[i]] = saved[i];
        }
        mesh.points[v] = old;
        return false;
    };
    // settle: boundary vertices left off the surface, towards their closest points
    if (opt.settle_rounds > 0) {
        const std::vector<Index>& bverts = bnd_vertices;  // ascending, as the boundary flags list them
        std::vector<Point> bp(bverts.size());
        std::vector<ClosestPoint> bcp(bverts.size());
        std::vector<std::pair<double, std::size_t>> off;
        auto measure_off = [&](double& worst) {
            for (std::size_t i = 0; i < bverts.size(); ++i) bp[i] = mesh.points[bverts[i]];
            surface.closest_points(bp, bcp, opt.threads);
            off.clear();
            worst = 0;
            for (std::size_t i = 0; i < bverts.size(); ++i) {
                worst = std::max(worst, bcp[i].distance);
                if (bcp[i].distance > abs_min) off.emplace_back(bcp[i].distance, i);
            }
            std::sort(off.begin(), off.end(), [](const auto& a, const auto& b) { return a.first > b.first || (a.first == b.first && a.second < b.second); });
        };
        double worst = 0;
        for (int round = 0; round < opt.settle_rounds; ++round) {
            measure_off(worst);
            if (round == 0) {
                r.off_before = static_cast<Index>(off.size());
                r.off_distance_before = worst;
            }
            if (off.empty()) break;
            prepare();
            std::fill(quad_done.begin(), quad_done.end(), 0);
            Index accepted = 0;
            for (const auto& [d, i] : off) {
                const Index v = bverts[i];
                bool busy = false;
                for (Index j = qoff[v]; j < qoff[v + 1]; ++j) busy = busy || quad_done[qadj[j]];
                if (busy) continue;
                const Point old = mesh.points[v];
                for (double f : {1.0, 0.5})
                    if (try_move(v, f == 1.0 ? bcp[i].point : Point(old + f * (bcp[i].point - old)))) {
                        ++accepted;
                        for (Index j = qoff[v]; j < qoff[v + 1]; ++j) quad_done[qadj[j]] = 1;
                        break;
                    }
            }
            r.settled += accepted;
            if (accepted == 0) break;
        }
        measure_off(worst);
        r.off_after = static_cast<Index>(off.size());
        r.off_distance_after = worst;
    }
    std::vector<std::pair<double, std::size_t>> far;
    double maxd = 0;
    // the first measurement decides whether anything is to be done (the adjacency and the mesh minimum only then)
    measure(far, maxd);
    r.far_before = static_cast<Index>(far.size());
    r.max_distance_before = maxd;
    if (far.empty()) {
        r.max_distance_after = maxd;
        return r;
    }
    prepare();
    bool measured_current = true;  // far / maxd describe the current boundary
    for (int round = 0; round < opt.rounds; ++round) {
        if (!measured_current) {
            measure(far, maxd);
            measured_current = true;
        }
        if (far.empty()) break;
        std::fill(quad_done.begin(), quad_done.end(), 0);
        Index accepted = 0;
        for (const auto& [dist, k] : far) {
            const std::size_t qi = static_cast<std::size_t>(cp[k].triangle) / 2;
            if (quad_done[qi]) continue;
            quad_done[qi] = 1;
            const Point& s = samples[k];
            const Quad& q = mesh.boundary[qi].nodes;
            std::array<std::pair<double, Index>, 4> cand;
            for (int j = 0; j < 4; ++j) cand[j] = {(mesh.points[q[j]] - s).norm(), q[j]};
            std::sort(cand.begin(), cand.end());
            bool moved = false;
            for (const auto& [dd, v] : cand) {
                const Point old = mesh.points[v];
                for (double f : {1.0, 0.5, 0.25}) {
                    const Point x = f == 1.0 ? s : surface.closest_point(Point(old + f * (s - old))).point;
                    if (!((x - s).norm() < dd)) continue;
                    if (try_move(v, x)) {
                        moved = true;
                        break;
                    }
                }
                if (moved) {
                    for (Index j = qoff[v]; j < qoff[v + 1]; ++j) quad_done[qadj[j]] = 1;
                    break;
                }
            }
            accepted += moved;
        }
        r.moves += accepted;
        if (accepted == 0) break;
        measured_current = false;
    }
    // the last measurement stands when nothing moved since (no moves in the last round, or nothing far)
    if (!measured_current) measure(far, maxd);
    r.far_after = static_cast<Index>(far.size());
    r.max_distance_after = maxd;
    return r;
}

HEXGEN_NAMESPACE_END
