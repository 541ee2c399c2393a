// hexgen/boundary/buffer_layer.hpp
// Projection and buffer layers (paper Sec. 2.3, Fig. 7 d): project the boundary vertices of the core
// mesh onto the surface and join each core boundary quad to its projected quad by one hex (or two, when
// layers = 2: the layer is split at the midpoints).
//
// Input:  core HexMesh whose boundary (mesh.boundary, outward, e.g. from clear_buffer_zone) is a closed
//         2-manifold; a surface object with closest_point(p).point (geometry/SurfaceIndex or a stand-in).
// Output: BufferLayerResult { HexMesh mesh; BufferLayerReport report; }. mesh holds the core hexes
//         (same ids, same points first) followed by the buffer hexes; its boundary is the projected quads,
//         outward; cell_attributes are carried over (a buffer hex takes the value of its core hex) and
//         "region" is set to 0 for core hexes, 1 for buffer hexes.
//
// Folding guard. Target of a boundary vertex v, by level (a vertex moves up a level while one of its
// buffer hexes fails the check):
//   level 0        the closest surface point t0 = closest_point(v)
//   level 1        the hit of the ray from v along n(v) (n: the area-averaged normal of the core quads at v,
//                  smoothed over two rings of boundary neighbours): Newton-like steps "intersect the ray
//                  with the plane of the current closest triangle, project" when the surface offers
//                  triangle_normal(t) (SurfaceIndex does), else closest_point(v + |t0 - v| n(v)). It spreads
//                  the vertices that closest-point projection collapses onto a convex edge or corner.
//                  When the steps do not converge the target is v + |t0 - v| n(v) (between core and surface).
//   levels 2..1+S  surface smoothing (S = surface_rounds, default 0: it rarely helps): closest_point(mean
//                  of the neighbours' targets)
//   levels 2+S..   (blend_rounds of them) v + 2^-k |t1 - v| m(v), m the unsmoothed area-averaged normal
//                  (positive against every core quad at a staircase corner): a point between the core
//                  vertex and the surface, which unfolds but leaves the vertex off the surface (the
//                  smoothing stage projects it back)
// Reach (reach_rounds > 0, the surface is a SurfaceIndex): closest-point projection of the core never reaches
// convex corners and the tips of parts thinner than the core can follow (tetrahedron corners, ear tips). Each
// round indexes the projected quads, measures every input vertex against them, and for each one farther than
// reach_factor x the local edge (farthest first, one move per quad per round) moves the target of the
// nearest corner of its nearest projected quad onto it, or 1/2 or 1/4 of the way (then onto the surface),
// when the buffer hexes at that vertex stay above min(reach_min_scaled_jacobian, their value) and unfolded.
// Check of a buffer hex: scaled Jacobian > min_scaled_jacobian, no degenerate edge, and each corner of the
// projected quad turns the same way as the core quad normal. Hexes still failing after the last level are
// left as they are and counted in report.folded (the smoothing / untangling stage is the next line of defence).
//
// Usage:
//   BufferLayerResult r = add_buffer_layers(zone.core, index, {.layers = 2, .threads = 2});
//
// snap_to_surface(mesh, surface, options): the last touch after smoothing. Every boundary vertex farther
// than tolerance from the surface is moved to its closest point, or failing that to 1/2, 1/4 of the way,
// when all its hexes keep a scaled Jacobian above min_scaled_jacobian (and above their current value when
// they are already below it); failing that, onto the surface with its interior edge neighbours dragged
// along by drag_fraction of the move (same acceptance over all the hexes touched); returns how many
// boundary vertices are still off the surface.
#pragma once
#include <algorithm>
#include <cmath>
#include <vector>

#include "../core/hex_mesh.hpp"
#include "../core/parallel.hpp"
#include "../core/progress.hpp"
#include "detail/hex_adjacency.hpp"
#include "../geometry/surface_index.hpp"
#include "../quality/scaled_jacobian.hpp"

HEXGEN_NAMESPACE_BEGIN

struct BufferLayerOptions {
    /// 1: one hex per boundary quad; 2: the layer is split in two at the midpoints. Default 1.
    int layers = 1;
    /// A buffer hex is accepted when its scaled Jacobian exceeds this. Default 0 (positive).
    double min_scaled_jacobian = 0.0;
    /// Surface-smoothing fallback rounds (see the header comment). Default 0.
    int surface_rounds = 0;
    /// Blending fallback rounds, after the surface rounds (0: never leave the surface). Default 6.
    int blend_rounds = 6;
    /// Reach rounds (see the header comment): input vertices farther than reach_factor x the local edge from
    /// the projected boundary pull the nearest boundary vertex onto them (convex corners, tips of thin
    /// parts the closest-point projection of the core never reaches). 0: off. Default 0 (off). Measured with
    /// 8 rounds on the default pipeline (Hausdorff % of the diagonal, min SJ after smoothing): tetrahedron
    /// 7.10 -> 5.41 (0.471 -> 0.408), armadillo 7.16 -> 6.27 (0.093 -> 0.089), spot 1.85 -> 1.22 (0.283 ->
    /// 0.196), bunny, fandisk, fertility unchanged; the smoothing ends lower next to pulled vertices.
    int reach_rounds = 0;
    /// A surface point is "not reached" when its distance to the projected boundary exceeds this x the mean
    /// edge of the nearest projected quad. Default 1 (measured: 0.5 moves ~20x more vertices on armadillo and
    /// the smoothing then ends lower, min SJ 0.093 -> 0.017).
    double reach_factor = 1.0;
    /// A reach move is accepted only when every buffer hex at the moved vertex keeps a scaled Jacobian above
    /// min(this, its value before) and passes the folding check. Default 0.2.
    double reach_min_scaled_jacobian = 0.2;
    /// Threads for the projections (<= 0: all hardware threads). Default 1.
    int threads = 1;
    /// Progress callback (stage name "buffer_layer").
    Progress progress{};
};

struct BufferLayerReport {
    Index boundary_vertices = 0;
    Index normal_guided = 0;  ///< vertices that needed level >= 1
    Index wrong_sheet = 0;    ///< vertices whose closest point faced away from the core normal (started at level 1)
    Index surface_smoothed = 0;  ///< vertices moved by the surface-smoothing fallback
    Index blended = 0;        ///< vertices whose target is off the surface (blending fallback)
    Index reached = 0;        ///< reach moves accepted (vertices pulled onto unreached surface points)
    Index folded = 0;         ///< buffer hexes still failing the check after max_level
    Index buffer_hexes = 0;
    double min_buffer_scaled_jacobian = 1.0;  ///< over the buffer hexes of the unsplit layer
    double max_projection_distance = 0.0;     ///< longest core-vertex-to-target move
};

struct BufferLayerResult {
    HexMesh mesh;
    BufferLayerReport report;
};

namespace detail {
template <class S>
concept HasTriangleNormal = requires(const S& s, const Point& p) {
    s.closest_point(p).triangle;
    s.triangle_normal(s.closest_point(p).triangle);
};
/// First hit of the ray p + s n (s > 0, 0 < s <= max_s) with the surface by sphere tracing on the unsigned
/// distance (each step is safe: no surface point is nearer than the distance); the closest point of the
/// last ray point when it converges, else `fallback`.
template <class Surface>
Point ray_first_hit(const Surface& surface, const Point& p, const Vec3& n, double max_s, double tol, const Point& fallback) {
    double s = 0;
    for (int k = 0; k < 64; ++k) {
        const Point y = p + s * n;
        const Point q = surface.closest_point(y).point;
        const double d = (q - y).norm();
        if (d <= tol) return q;
        s += d;
        if (s > max_s) break;
    }
    return fallback;
}
/// Approximate hit of the ray p + s n (s > 0) with the surface (see the header comment, level 1).
template <class Surface>
Point ray_target(const Surface& surface, const Point& p, const Vec3& n, const Point& closest) {
    const double d = (closest - p).norm();
    if constexpr (HasTriangleNormal<Surface>) {
        auto cp = surface.closest_point(closest);
        Point x = cp.point;
        for (int k = 0; k < 4; ++k) {
            if (cp.triangle < 0) break;
            const Vec3 nt = surface.triangle_normal(cp.triangle);
            const double denom = n.dot(nt);
            if (!(std::abs(denom) > 0.3)) break;
            const double s = (x - p).dot(nt) / denom;
            if (!(s > 0) || s > 4 * d) break;
            const Point y = p + s * n;
            cp = surface.closest_point(y);
            const double gap = (cp.point - y).norm();
            x = cp.point;
            if (gap <= 1e-9 * std::max(d, 1e-300)) return x;
        }
        return p + d * n;
    } else {
        return surface.closest_point(p + d * n).point;
    }
}
}  // namespace detail

namespace detail {
/// Scaled Jacobian of the buffer hex over boundary quad q with targets `target`, or -2 when it folds (a
/// degenerate hex, or a projected corner turning against the core quad normal `qn`).
inline double buffer_hex_quality(const HexMesh& C, const BoundaryQuad& q, const std::vector<Index>& bid,
                                 const std::vector<Point>& target, const Vec3& qn) {
    std::array<Point, 8> P;
    for (int k = 0; k < 4; ++k) {
        P[k] = C.points[q.nodes[k]];
        P[k + 4] = target[bid[q.nodes[k]]];
    }
    const HexJacobian J = hex_jacobian(P);
    if (J.degenerate) return -2;
    for (int k = 0; k < 4; ++k) {
        const Vec3 e1 = P[4 + (k + 1) % 4] - P[4 + k], e2 = P[4 + (k + 3) % 4] - P[4 + k];
        if (!(e1.cross(e2).dot(qn) > 0)) return -2;
    }
    return J.scaled_jacobian;
}

/// The reach rounds of add_buffer_layers (see the header comment of buffer_layer.hpp); returns the moves.
template <class Surface>
Index reach_surface(const HexMesh& C, const Surface& surface, const std::vector<Index>& bid, const std::vector<Index>& bverts,
                    const std::vector<Vec3>& qnormal, std::vector<Point>& target, const BufferLayerOptions& opt) {
    const SurfaceMesh& S = surface.surface();
    const std::size_t nq = C.boundary.size(), nb = bverts.size();
    if (nq == 0) return 0;
    // input vertices of used triangles
    std::vector<std::uint8_t> used(S.points.size(), 0);
    for (Index t = 0; t < S.num_triangles(); ++t)
        if (surface.uses_triangle(t))
            for (Index v : S.triangles[t]) used[v] = 1;
    std::vector<Point> samples;
    for (std::size_t v = 0; v < S.points.size(); ++v)
        if (used[v]) samples.push_back(S.points[v]);
    if (samples.empty()) return 0;
    // boundary vertex -> boundary quads (CSR)
    std::vector<Index> qoff(nb + 1, 0), qadj(4 * nq);
    for (const auto& q : C.boundary)
        for (Index v : q.nodes) ++qoff[bid[v] + 1];
    for (std::size_t i = 1; i <= nb; ++i) qoff[i] += qoff[i - 1];
    {
        std::vector<Index> fill(qoff.begin(), qoff.end() - 1);
        for (std::size_t qi = 0; qi < nq; ++qi)
            for (Index v : C.boundary[qi].nodes) qadj[fill[bid[v]]++] = static_cast<Index>(qi);
    }
    auto around = [&](std::size_t i) {
        double w = 1;
        for (Index j = qoff[i]; j < qoff[i + 1]; ++j) w = std::min(w, buffer_hex_quality(C, C.boundary[qadj[j]], bid, target, qnormal[qadj[j]]));
        return w;
    };
    Index moves = 0;
    std::vector<ClosestPoint> cp(samples.size());
    std::vector<std::uint8_t> quad_done(nq, 0);
    for (int round = 0; round < opt.reach_rounds; ++round) {
        SurfaceMesh bs;
        bs.points = target;
        bs.triangles.reserve(2 * nq);
        for (const auto& q : C.boundary) {
            const Index a = bid[q.nodes[0]], b = bid[q.nodes[1]], c = bid[q.nodes[2]], d = bid[q.nodes[3]];
            bs.triangles.push_back({a, b, c});
            bs.triangles.push_back({a, c, d});
        }
        const SurfaceIndex bidx(bs, {.repair_orientation = false, .threads = opt.threads});
        bidx.closest_points(samples, cp, opt.threads);
        std::vector<std::pair<double, std::size_t>> far;  // (distance, sample)
        for (std::size_t k = 0; k < samples.size(); ++k) {
            if (cp[k].triangle < 0) continue;
            const auto& q = C.boundary[static_cast<std::size_t>(cp[k].triangle) / 2].nodes;
            double e = 0;
            for (int j = 0; j < 4; ++j) e += (target[bid[q[j]]] - target[bid[q[(j + 1) % 4]]]).norm();
            if (cp[k].distance > opt.reach_factor * 0.25 * e) far.emplace_back(cp[k].distance, k);
        }
        if (far.empty()) break;
        std::sort(far.begin(), far.end(), [](const auto& a, const auto& b) { return a.first > b.first || (a.first == b.first && a.second < b.second); });
        std::fill(quad_done.begin(), quad_done.end(), 0);
        Index accepted = 0;
        for (const auto& [dist, k] : far) {
            const std::size_t qi = static_cast<std::size_t>(cp[k].triangle) / 2;
            if (quad_done[qi]) continue;
            quad_done[qi] = 1;
            const Point& s = samples[k];
            const auto& q = C.boundary[qi].nodes;
            // corners of the quad, nearest to the sample first
            std::array<std::pair<double, std::size_t>, 4> cand;
            for (int j = 0; j < 4; ++j) cand[j] = {(target[bid[q[j]]] - s).norm(), bid[q[j]]};
            std::sort(cand.begin(), cand.end());
            bool moved = false;
            for (const auto& [dd, i] : cand) {
                const double need = std::min(around(i), opt.reach_min_scaled_jacobian);
                const Point old = target[i];
                for (double f : {1.0, 0.5, 0.25}) {
                    target[i] = f == 1.0 ? s : surface.closest_point(Point(old + f * (s - old))).point;
                    if ((target[i] - s).norm() < dd && around(i) > need) {
                        moved = true;
                        break;
                    }
                }
                if (moved) {
                    for (Index j = qoff[i]; j < qoff[i + 1]; ++j) quad_done[qadj[j]] = 1;
                    break;
                }
                target[i] = old;
            }
            accepted += moved;
        }
        moves += accepted;
        if (accepted == 0) break;
    }
    return moves;
}
}  // namespace detail

/// Projects the core boundary onto the surface and adds the buffer layer(s) (see the header comment).
template <class Surface>
BufferLayerResult add_buffer_layers(const HexMesh& core, const Surface& surface, const BufferLayerOptions& opt = {}) {
    if (opt.layers != 1 && opt.layers != 2) throw Error("buffer layers: layers must be 1 or 2");
    HexMesh tmp;
    const HexMesh* cm = &core;
    if (core.boundary.empty() && !core.hexes.empty()) {
        tmp = core;
        compute_boundary(tmp);
        cm = &tmp;
    }
    const HexMesh& C = *cm;
    BufferLayerResult res;
    auto& rep = res.report;
    opt.progress.report("buffer_layer", 0.0);

    // boundary vertices
    const Index np = C.num_points();
    std::vector<Index> bid(np, invalid_index);
    std::vector<Index> bverts;
    for (const auto& q : C.boundary)
        for (Index v : q.nodes)
            if (bid[v] == invalid_index) {
                bid[v] = static_cast<Index>(bverts.size());
                bverts.push_back(v);
            }
    const std::size_t nb = bverts.size();
    rep.boundary_vertices = static_cast<Index>(nb);
    std::vector<Vec3> normal(nb, Vec3::Zero());
    std::vector<Vec3> qnormal(C.boundary.size());
    for (std::size_t i = 0; i < C.boundary.size(); ++i) {
        const auto& n = C.boundary[i].nodes;
        const Vec3 a = C.points[n[2]] - C.points[n[0]], b = C.points[n[3]] - C.points[n[1]];
        qnormal[i] = 0.5 * a.cross(b);
        for (Index v : n) normal[bid[v]] += qnormal[i];
    }
    for (auto& n : normal) {
        const double l = n.norm();
        if (l > 0) n /= l;
    }
    // neighbours along boundary edges (CSR); the normals are smoothed over them below
    std::vector<Index> noff(nb + 1, 0), nadj;
    {
        std::vector<std::pair<Index, Index>> e;
        e.reserve(C.boundary.size() * 4);
        for (const auto& q : C.boundary)
            for (int k = 0; k < 4; ++k) e.emplace_back(bid[q.nodes[k]], bid[q.nodes[(k + 1) % 4]]);
        for (std::size_t i = 0, n0 = e.size(); i < n0; ++i) e.emplace_back(e[i].second, e[i].first);
        std::sort(e.begin(), e.end());
        e.erase(std::unique(e.begin(), e.end()), e.end());
        for (const auto& [a, b] : e) ++noff[a + 1];
        for (std::size_t i = 1; i <= nb; ++i) noff[i] += noff[i - 1];
        nadj.resize(e.size());
        for (std::size_t i = 0; i < e.size(); ++i) nadj[i] = e[i].second;
    }
    const std::vector<Vec3> raw_normal = normal;
    for (int it = 0; it < 2; ++it) {
        std::vector<Vec3> sm(nb);
        for (std::size_t i = 0; i < nb; ++i) {
            Vec3 m = normal[i];
            for (Index j = noff[i]; j < noff[i + 1]; ++j) m += normal[nadj[j]];
            const double l = m.norm();
            sm[i] = l > 0 ? Vec3(m / l) : normal[i];
        }
        normal.swap(sm);
    }

    std::vector<Point> t0(nb), t1(nb, Point::Zero()), target(nb);
    std::vector<std::uint8_t> has_t1(nb, 0);
    std::vector<int> level(nb, 0);
    // level 0; a closest point on a sheet facing away from the core normal (the far side of a thin part, or
    // across a slot) starts at level 1 (the ray along the normal), before any check
    std::vector<std::uint8_t> wrong_sheet(nb, 0);
    parallel_for(nb, opt.threads, [&](std::size_t i) {
        const auto cp = surface.closest_point(C.points[bverts[i]]);
        t0[i] = cp.point;
        if constexpr (detail::HasTriangleNormal<Surface>) {
            if (cp.triangle >= 0 && surface.triangle_normal(cp.triangle).dot(normal[i]) < 0) wrong_sheet[i] = 1;
        }
    }, 256);
    target = t0;
    for (std::size_t i = 0; i < nb; ++i)
        if (wrong_sheet[i]) {
            const Point& p = C.points[bverts[i]];
            const double d = (t0[i] - p).norm();
            target[i] = detail::ray_first_hit(surface, p, normal[i], 4 * d + 1e-300, 1e-3 * d, t0[i]);
            level[i] = 1;
            ++rep.wrong_sheet;
        }
    opt.progress.report("buffer_layer", 0.4);

    auto check = [&](std::size_t qi) {
        const auto& n = C.boundary[qi].nodes;
        std::array<Point, 8> P;
        for (int k = 0; k < 4; ++k) {
            P[k] = C.points[n[k]];
            P[k + 4] = target[bid[n[k]]];
        }
        const HexJacobian J = hex_jacobian(P);
        if (J.degenerate || !(J.scaled_jacobian > opt.min_scaled_jacobian)) return false;
        for (int k = 0; k < 4; ++k) {
            const Vec3 e1 = P[4 + (k + 1) % 4] - P[4 + k], e2 = P[4 + (k + 3) % 4] - P[4 + k];
            if (!(e1.cross(e2).dot(qnormal[qi]) > 0)) return false;
        }
        return true;
    };

    std::vector<std::uint8_t> ok(C.boundary.size(), 0);
    std::vector<std::uint8_t> bump(nb, 0), smoothed(nb, 0);
    const int S = std::max(0, opt.surface_rounds);
    const int max_level = 1 + S + std::max(0, opt.blend_rounds);
    for (int round = 0;; ++round) {
        parallel_for(C.boundary.size(), opt.threads, [&](std::size_t qi) { ok[qi] = check(qi); });
        bool any = false;
        std::fill(bump.begin(), bump.end(), 0);
        for (std::size_t qi = 0; qi < C.boundary.size(); ++qi)
            if (!ok[qi])
                for (Index v : C.boundary[qi].nodes)
                    if (level[bid[v]] < max_level) bump[bid[v]] = 1, any = true;
        if (!any) break;
        std::vector<std::size_t> moved;
        for (std::size_t i = 0; i < nb; ++i)
            if (bump[i]) moved.push_back(i);
        const std::vector<Point> prev = target;  // Jacobi: every move reads the previous round
        parallel_for(moved.size(), opt.threads, [&](std::size_t k) {
            const std::size_t i = moved[k];
            const int L = ++level[i];
            const Point& p = C.points[bverts[i]];
            if (L == 1) {
                target[i] = detail::ray_target(surface, p, normal[i], t0[i]);
            } else if (L <= 1 + S) {
                Point m = Point::Zero();
                for (Index j = noff[i]; j < noff[i + 1]; ++j) m += prev[nadj[j]];
                m /= std::max<Index>(1, noff[i + 1] - noff[i]);
                target[i] = surface.closest_point(m).point;
                smoothed[i] = 1;
            } else {
                if (!has_t1[i]) {
                    t1[i] = prev[i];
                    has_t1[i] = 1;
                }
                target[i] = p + std::ldexp(1.0, -(L - 1 - S)) * (t1[i] - p).norm() * raw_normal[i];
            }
        }, 64);
    }
    if constexpr (requires { surface.surface(); surface.uses_triangle(Index{0}); }) {
        if (opt.reach_rounds > 0) rep.reached = detail::reach_surface(C, surface, bid, bverts, qnormal, target, opt);
    }
    for (std::size_t i = 0; i < nb; ++i) {
        rep.normal_guided += level[i] >= 1;
        rep.surface_smoothed += smoothed[i];
        rep.blended += level[i] >= 2 + S;
        rep.max_projection_distance = std::max(rep.max_projection_distance, (target[i] - C.points[bverts[i]]).norm());
    }
    opt.progress.report("buffer_layer", 0.8);

    // assemble
    HexMesh& M = res.mesh;
    M.points = C.points;
    M.hexes = C.hexes;
    const Index top0 = static_cast<Index>(M.points.size());
    M.points.insert(M.points.end(), target.begin(), target.end());
    Index mid0 = invalid_index;
    if (opt.layers == 2) {
        mid0 = static_cast<Index>(M.points.size());
        for (std::size_t i = 0; i < nb; ++i) M.points.push_back(0.5 * (C.points[bverts[i]] + target[i]));
    }
    for (const auto& [name, values] : C.cell_attributes) {
        if (values.size() != C.hexes.size()) continue;
        auto& out = M.cell_attributes[name];
        out = values;
        for (const auto& q : C.boundary) {
            const std::int32_t val = q.hex != invalid_index ? values[q.hex] : 0;
            for (int l = 0; l < opt.layers; ++l) out.push_back(val);
        }
    }
    for (std::size_t qi = 0; qi < C.boundary.size(); ++qi) {
        const auto& n = C.boundary[qi].nodes;
        std::array<Point, 8> P;
        Quad top{}, mid{};
        for (int k = 0; k < 4; ++k) {
            P[k] = C.points[n[k]];
            P[k + 4] = target[bid[n[k]]];
            top[k] = top0 + bid[n[k]];
            if (opt.layers == 2) mid[k] = mid0 + bid[n[k]];
        }
        const HexJacobian J = hex_jacobian(P);
        rep.min_buffer_scaled_jacobian = std::min(rep.min_buffer_scaled_jacobian, J.scaled_jacobian);
        rep.folded += !ok[qi];
        if (opt.layers == 1) {
            M.hexes.push_back({n[0], n[1], n[2], n[3], top[0], top[1], top[2], top[3]});
        } else {
            M.hexes.push_back({n[0], n[1], n[2], n[3], mid[0], mid[1], mid[2], mid[3]});
            M.hexes.push_back({mid[0], mid[1], mid[2], mid[3], top[0], top[1], top[2], top[3]});
        }
        M.boundary.push_back({top, M.num_hexes() - 1, 1, C.boundary[qi].tag});
    }
    auto& region = M.cell_attributes["region"];
    region.assign(M.hexes.size(), 1);
    std::fill(region.begin(), region.begin() + C.num_hexes(), 0);
    rep.buffer_hexes = M.num_hexes() - C.num_hexes();
    opt.progress.report("buffer_layer", 1.0);
    return res;
}

struct SnapOptions {
    double tolerance = 0.0;            ///< "on the surface" distance (world); 0: 1e-6 x the mesh's bounding-box diagonal
    double min_scaled_jacobian = 0.05; ///< hexes around a moved vertex must stay above this (or not get worse)
    int rounds = 6;                    ///< passes over the off-surface vertices. Default 6.
    /// When a vertex cannot move alone, move it with its interior edge neighbours dragged along by
    /// drag_fraction of its displacement (the buffer hex under it keeps its height). Default 0.5; 0: off.
    double drag_fraction = 0.5;
    int threads = 1;  ///< threads for the closest points (the result does not depend on it). Default 1.
};

struct SnapReport {
    Index off_before = 0;  ///< boundary vertices off the surface on entry
    Index snapped = 0;     ///< moved onto the surface
    Index moved_closer = 0;///< moved part of the way
    Index dragged = 0;     ///< moved onto the surface with interior neighbours dragged along
    Index off_after = 0;   ///< still off the surface
};

/// Moves boundary vertices onto the surface where the hexes allow it (see the header comment).
template <class Surface>
SnapReport snap_to_surface(HexMesh& mesh, const Surface& surface, const SnapOptions& opt = {}) {
    SnapReport r;
    if (mesh.hexes.empty()) return r;
    if (mesh.boundary.empty()) compute_boundary(mesh);
    const double tol = opt.tolerance > 0 ? opt.tolerance : 1e-6 * mesh.bounding_box().diagonal();
    const detail::VertexHexes vh = detail::vertex_hexes(mesh, opt.threads);
    std::vector<Index> bv;
    for (const auto& q : mesh.boundary)
        for (Index v : q.nodes) bv.push_back(v);
    std::sort(bv.begin(), bv.end());
    bv.erase(std::unique(bv.begin(), bv.end()), bv.end());
    std::vector<std::uint8_t> off(bv.size(), 0), partial(bv.size(), 0);
    std::vector<std::uint8_t> on_boundary(mesh.points.size(), 0);
    for (Index v : bv) on_boundary[v] = 1;
    std::vector<Index> inner;
    std::vector<Point> saved;
    auto worst_around = [&](Index v) { return detail::worst_scaled_jacobian_around(mesh, vh, v); };
    // a boundary vertex moves only when its turn comes (the dragged neighbours are interior vertices), so the
    // closest points of a round can all be taken at its start, in parallel
    std::vector<Point> closest(bv.size());
    for (int round = 0; round < std::max(1, opt.rounds); ++round) {
        Index still = 0;
        parallel_for_dynamic(bv.size(), opt.threads, [&](std::size_t i) { closest[i] = surface.closest_point(mesh.points[bv[i]]).point; }, 256);
        for (std::size_t i = 0; i < bv.size(); ++i) {
            const Index v = bv[i];
            const Point p = mesh.points[v];
            const Point c = closest[i];
            if ((c - p).norm() <= tol) {
                off[i] = 0;
                continue;
            }
            if (round == 0) ++r.off_before;
            const double before = worst_around(v);
            const double need = std::min(before, opt.min_scaled_jacobian);
            bool moved = false;
            for (double f : {1.0, 0.5, 0.25}) {
                mesh.points[v] = p + f * (c - p);
                if (worst_around(v) > need) {
                    moved = true;
                    if (f == 1.0) off[i] = 0;
                    else partial[i] = 1, off[i] = 1, ++still;
                    break;
                }
            }
            if (!moved && opt.drag_fraction > 0) {
                // drag the interior edge neighbours along
                mesh.points[v] = p;
                detail::interior_edge_neighbours(mesh, vh, on_boundary, v, inner);
                double before_all = before;
                for (Index w : inner) before_all = std::min(before_all, worst_around(w));
                const double need_all = std::min(before_all, opt.min_scaled_jacobian);
                saved.clear();
                for (Index w : inner) saved.push_back(mesh.points[w]);
                const Vec3 dv = c - p;
                mesh.points[v] = c;
                for (Index w : inner) mesh.points[w] += opt.drag_fraction * dv;
                double after = worst_around(v);
                for (Index w : inner) after = std::min(after, worst_around(w));
                if (after > need_all) {
                    moved = true;
                    off[i] = 0;
                    ++r.dragged;
                } else {
                    mesh.points[v] = p;
                    for (std::size_t k = 0; k < inner.size(); ++k) mesh.points[inner[k]] = saved[k];
                }
            }
            if (!moved) {
                mesh.points[v] = p;
                off[i] = 1;
                ++still;
            }
        }
        if (still == 0) break;
    }
    for (std::size_t i = 0; i < bv.size(); ++i) {
        r.off_after += off[i];
        r.moved_closer += partial[i] && off[i];
    }
    r.snapped = r.off_before - r.off_after;
    return r;
}

HEXGEN_NAMESPACE_END
