// hexgen/features/preserve_features.hpp
// Sharp-feature preservation on a projected hex mesh (the paper's method, §4): every feature curve becomes a
// chain of mesh boundary edges lying on the curve, every corner a mesh vertex.
//
//   FeatureReport preserve_features(HexMesh& mesh, const SurfaceIndex& surface, const FeatureSet& features,
//                                   const PreserveOptions& options = {})
// Input: a hex mesh whose boundary vertices lie on (or near) the surface (the pipeline's output after its
// projection / smoothing stages; mesh.boundary is computed when empty), the SurfaceIndex of the surface the
// features were found on (same vertex and triangle ids), and the FeatureSet.
// Method: (1) each corner is mapped to a nearby boundary node: among the nodes within half a mean boundary edge
//   of the nearest one, the node whose boundary edges best align with the corner's incident curves; (2) curves,
//   longest first, are joined between their joint points by a shortest path over boundary edges (Dijkstra;
//   edge weight = length x (1 + penalty x distance to the curve / mean edge), searched first inside a corridor of
//   1, 2, 4 mean boundary edges around the curve so that the path cannot short-cut it), nodes used by a previous curve or
//   by a corner are not reused (except the path's own ends); closed curves without corners get three anchors;
//   (3) chain nodes move onto their curve (closest point), corners onto the corner; inverted hexes are then
//   untangled with the feature nodes locked (quality/untangle.hpp), and where that fails the offending feature
//   nodes are moved back part of the way; (4) optionally the quality stage runs with feature nodes locked.
// Output: mesh.points moved in place (topology unchanged), and a FeatureReport with per-curve chains, per-vertex
// constraints (what a smoothing stage must honour), Hausdorff distances curve <-> chain, quality, timings.
// Deterministic: no threads in the matching; the quality calls are deterministic on any thread count.
#pragma once
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <queue>
#include <span>
#include <vector>

#include "../core/hex_mesh.hpp"
#include "../geometry/polyline_projection.hpp"
#include "../geometry/surface_index.hpp"
#include "../quality/improve.hpp"
#include "../quality/scaled_jacobian.hpp"
#include "../quality/untangle.hpp"
#include "feature_set.hpp"

HEXGEN_NAMESPACE_BEGIN

/// What a mesh vertex may do in later smoothing.
enum class VertexConstraint : std::uint8_t {
    interior = 0,  ///< free
    surface = 1,   ///< boundary vertex: stays on the surface
    curve = 2,     ///< on feature curve curve_of_vertex[v]: may slide only along it
    corner = 3     ///< feature corner: fixed
};

struct PreserveOptions {
    double distance_penalty = 4.0;  ///< Dijkstra edge weight = length x (1 + this x distance-to-curve / mean edge). Default 4.
    double corner_window = 0.5;     ///< corner candidates: within this x mean boundary edge of the nearest node. Default 0.5.
    int backoff_steps = 6;          ///< halvings of a feature node's move when its hexes stay inverted. Default 6.
    bool untangle = true;           ///< untangle inverted hexes after the move (feature nodes locked). Default on.
    bool improve = true;            ///< run improve_quality afterwards with feature nodes locked (no pillowing). Default on.
    int hausdorff_samples = 4;      ///< samples per segment (both polylines) for the Hausdorff distance. Default 4.
    int threads = 0;                ///< threads for the quality calls (<= 0: all hardware threads). Default 0.
    double max_seconds = 20.0;      ///< safety-net time budget of each untangle / quality call (<= 0: none). Default 20.
};

/// One preserved curve.
struct CurveChain {
    std::vector<Index> nodes;     ///< mesh vertices in curve order (closed curves: first not repeated)
    bool preserved = false;       ///< a chain joins the curve's joint points
    double hausdorff = 0.0;       ///< two-sided Hausdorff distance curve <-> chain (world units; inf if not preserved)
};

struct FeatureReport {
    Index curves_found = 0;
    Index curves_preserved = 0;
    Index corners_found = 0;
    Index corners_matched = 0;            ///< corners that are mesh vertices at the corner's position
    std::vector<CurveChain> chains;       ///< per curve of the FeatureSet (same order)
    std::vector<Index> corner_nodes;      ///< per FeatureSet corner, its mesh vertex (invalid_index if none)
    std::vector<VertexConstraint> constraint;  ///< per mesh vertex
    std::vector<Index> curve_of_vertex;   ///< per mesh vertex, the curve it is on (invalid_index otherwise)
    double max_hausdorff = 0.0;           ///< over preserved curves (world units)
    double max_hausdorff_relative = 0.0;  ///< / surface bounding-box diagonal
    Index inverted_after = 0;             ///< inverted hexes at the end
    double min_scaled_jacobian = 0.0;     ///< at the end
    Index feature_nodes_backed_off = 0;   ///< feature nodes left short of their curve to keep hexes valid
    Index hexes_over_curve = 0;           ///< hexes with more than two edges on one curve (need feature pillowing)
    Index hexes_over_patch = 0;           ///< hexes with more than one boundary face on one patch
    double seconds = 0.0;
    /// Locked flags (curve and corner vertices = 1) in the form the quality stage takes.
    std::vector<std::uint8_t> locked() const {
        std::vector<std::uint8_t> l(constraint.size(), 0);
        for (std::size_t i = 0; i < l.size(); ++i) l[i] = constraint[i] >= VertexConstraint::curve ? 1 : 0;
        return l;
    }
};

namespace detail {
/// Two-sided Hausdorff distance between two polylines, sampled.
inline double polyline_hausdorff(std::span<const Point> a, std::span<const Point> b, int samples) {
    auto one = [&](std::span<const Point> p, std::span<const Point> q) {
        double m = 0;
        for (std::size_t i = 0; i < p.size(); ++i) {
            const int k = (i + 1 < p.size()) ? samples : 1;
            for (int s = 0; s < k; ++s) {
                const Point x = (i + 1 < p.size()) ? Point(p[i] + (p[i + 1] - p[i]) * (double(s) / k)) : p[i];
                m = std::max(m, closest_point_on_polyline(x, q).distance);
            }
        }
        return m;
    };
    return std::max(one(a, b), one(b, a));
}
}  // namespace detail

inline FeatureReport preserve_features(HexMesh& mesh, const SurfaceIndex& surface, const FeatureSet& fs,
                                       const PreserveOptions& opt = {}) {
    const auto t0 = std::chrono::steady_clock::now();
    FeatureReport r;
    if (mesh.boundary.empty()) compute_boundary(mesh);
    const Index np = mesh.num_points();
    const SurfaceMesh& sm = surface.surface();
    r.curves_found = static_cast<Index>(fs.curves.size());
    r.corners_found = static_cast<Index>(fs.corners.size());
    r.chains.resize(fs.curves.size());
    r.constraint.assign(np, VertexConstraint::interior);
    r.curve_of_vertex.assign(np, invalid_index);

    // boundary graph
    std::vector<std::array<Index, 2>> be;
    be.reserve(mesh.boundary.size() * 4);
    for (const BoundaryQuad& q : mesh.boundary)
        for (int k = 0; k < 4; ++k) {
            const Index a = q.nodes[k], b = q.nodes[(k + 1) % 4];
            be.push_back({std::min(a, b), std::max(a, b)});
            r.constraint[a] = VertexConstraint::surface;
        }
    std::sort(be.begin(), be.end());
    be.erase(std::unique(be.begin(), be.end()), be.end());
    std::vector<Index> first(np + 1, 0), adj(be.size() * 2);
    for (const auto& e : be) ++first[e[0] + 1], ++first[e[1] + 1];
    for (Index v = 0; v < np; ++v) first[v + 1] += first[v];
    {
        std::vector<Index> fill(first.begin(), first.end() - 1);
        for (const auto& e : be) adj[fill[e[0]]++] = e[1], adj[fill[e[1]]++] = e[0];
    }
    std::vector<Index> bnodes;
    for (Index v = 0; v < np; ++v)
        if (first[v + 1] > first[v]) bnodes.push_back(v);
    double h = 0;
    for (const auto& e : be) h += (mesh.points[e[0]] - mesh.points[e[1]]).norm();
    h = be.empty() ? 1.0 : h / static_cast<double>(be.size());
    if (bnodes.empty() || (fs.curves.empty() && fs.corners.empty())) {
        r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        return r;
    }

    std::vector<std::uint8_t> used(np, 0);  // 1 = on a chain, 2 = corner
    std::vector<Point> target(np);
    std::vector<std::uint8_t> has_target(np, 0);

    // (1) corners
    r.corner_nodes.assign(fs.corners.size(), invalid_index);
    std::vector<Index> corner_slot(sm.points.size(), invalid_index);
    for (std::size_t i = 0; i < fs.corners.size(); ++i) corner_slot[fs.corners[i]] = static_cast<Index>(i);
    std::vector<std::vector<Vec3>> corner_dirs(fs.corners.size());
    for (const FeatureCurve& c : fs.curves) {
        if (c.closed || c.points.size() < 2) continue;
        const Index a = corner_slot[c.vertices.front()], b = corner_slot[c.vertices.back()];
        if (a != invalid_index) corner_dirs[a].push_back((c.points[1] - c.points[0]).normalized());
        if (b != invalid_index) corner_dirs[b].push_back((c.points[c.points.size() - 2] - c.points.back()).normalized());
    }
    std::vector<std::pair<double, Index>> cand;
    for (std::size_t i = 0; i < fs.corners.size(); ++i) {
        const Point& p = sm.points[fs.corners[i]];
        cand.clear();
        for (const Index v : bnodes)
            if (!used[v]) cand.push_back({(mesh.points[v] - p).norm(), v});
        if (cand.empty()) continue;
        std::sort(cand.begin(), cand.end());
        const double lim = cand[0].first + opt.corner_window * h;
        double best = std::numeric_limits<double>::infinity();
        Index pick = invalid_index;
        for (std::size_t k = 0; k < cand.size() && k < 12 && cand[k].first <= lim; ++k) {
            const Index v = cand[k].second;
            double misalign = 0;
            for (const Vec3& d : corner_dirs[i]) {
                double c = -1;
                for (Index j = first[v]; j < first[v + 1]; ++j)
                    c = std::max(c, (mesh.points[adj[j]] - mesh.points[v]).normalized().dot(d));
                misalign += 1 - c;
            }
            if (!corner_dirs[i].empty()) misalign /= static_cast<double>(corner_dirs[i].size());
            const double score = cand[k].first + h * misalign;
            if (score < best) best = score, pick = v;
        }
        r.corner_nodes[i] = pick;
        used[pick] = 2;
        target[pick] = p;
        has_target[pick] = 1;
        r.constraint[pick] = VertexConstraint::corner;
    }

    // (2) curves, longest first
    std::vector<Index> order(fs.curves.size());
    std::iota(order.begin(), order.end(), 0);
    std::vector<double> len(fs.curves.size());
    for (std::size_t i = 0; i < len.size(); ++i) len[i] = fs.curves[i].length();
    std::stable_sort(order.begin(), order.end(), [&](Index a, Index b) { return len[a] > len[b]; });

    std::vector<double> dcache(np, -1.0), dist(np);
    std::vector<Index> touched, prev(np, invalid_index);
    std::vector<std::uint8_t> done(np, 0);
    std::vector<Index> stamp(np, 0), inchain(np, 0);
    Index stamp_id = 0;
    for (const Index ci : order) {
        const FeatureCurve& c = fs.curves[ci];
        CurveChain& chain = r.chains[ci];
        if (c.points.size() < 2) continue;
        auto dcurve = [&](Index v) {
            if (dcache[v] < 0) {
                dcache[v] = closest_point_on_polyline(mesh.points[v], c.points).distance;
                touched.push_back(v);
            }
            return dcache[v];
        };
        auto nearest_free = [&](const Point& p) {
            double bd = std::numeric_limits<double>::infinity();
            Index bv = invalid_index;
            for (const Index v : bnodes)
                if (!used[v]) {
                    const double d = (mesh.points[v] - p).squaredNorm();
                    if (d < bd) bd = d, bv = v;
                }
            return bv;
        };
        // joint points
        std::vector<Index> joints;
        if (!c.closed) {
            const Index a = corner_slot[c.vertices.front()], b = corner_slot[c.vertices.back()];
            joints.push_back(a != invalid_index ? r.corner_nodes[a] : nearest_free(c.points.front()));
            joints.push_back(b != invalid_index ? r.corner_nodes[b] : nearest_free(c.points.back()));
        } else {
            double acc = 0;
            std::size_t next = 0;
            for (std::size_t i = 0; i + 1 < c.points.size() && next < 3; ++i) {
                while (next < 3 && acc >= len[ci] * next / 3.0) {
                    const Index v = nearest_free(c.points[i]);
                    if (v != invalid_index) {
                        if (std::find(joints.begin(), joints.end(), v) == joints.end()) joints.push_back(v);
                        used[v] = 1;  // keep anchors apart
                    }
                    ++next;
                }
                acc += (c.points[i + 1] - c.points[i]).norm();
            }
            for (const Index v : joints) used[v] = 0;
            if (joints.size() >= 2) joints.push_back(joints.front());
        }
        bool ok = joints.size() >= 2;
        for (const Index v : joints) ok = ok && v != invalid_index;
        std::vector<Index> nodes;
        for (std::size_t s = 0; ok && s + 1 < joints.size(); ++s) {
            const Index src = joints[s], dst = joints[s + 1];
            if (src == dst) { ok = false; break; }
            // Dijkstra inside a corridor around the curve (1, 2, 4 mean edges, then anywhere)
            bool reached = false;
            for (const double rf : {1.0, 2.0, 4.0, std::numeric_limits<double>::infinity()}) {
                const double radius = rf * h;
                // Dijkstra (stamp marks the nodes seen in this search)
                ++stamp_id;
                using QE = std::pair<double, Index>;
                std::priority_queue<QE, std::vector<QE>, std::greater<QE>> pq;
                auto visit = [&](Index v) {
                    if (stamp[v] != stamp_id) { stamp[v] = stamp_id; done[v] = 0; dist[v] = std::numeric_limits<double>::infinity(); }
                };
                visit(src);
                dist[src] = 0;
                prev[src] = invalid_index;
                pq.push({0, src});
                while (!pq.empty()) {
                    const auto [d, u] = pq.top();
                    pq.pop();
                    if (done[u] || d > dist[u]) continue;
                    done[u] = 1;
                    if (u == dst) { reached = true; break; }
                    for (Index j = first[u]; j < first[u + 1]; ++j) {
                        const Index w = adj[j];
                        if (w != dst && (used[w] || inchain[w] == ci + 1 || dcurve(w) > radius)) continue;
                        visit(w);
                        if (done[w]) continue;
                        const Point mid = 0.5 * (mesh.points[u] + mesh.points[w]);
                        const double dm = closest_point_on_polyline(mid, c.points).distance;
                        const double wgt = (mesh.points[u] - mesh.points[w]).norm() *
                                           (1 + opt.distance_penalty * (dcurve(u) + dcurve(w) + 2 * dm) / (4 * h));
                        if (d + wgt < dist[w]) {
                            dist[w] = d + wgt;
                            prev[w] = u;
                            pq.push({dist[w], w});
                        }
                    }
                }
                if (reached) break;
            }
            if (!reached) { ok = false; break; }
            std::vector<Index> path;
            for (Index v = dst; v != invalid_index; v = prev[v]) path.push_back(v);
            std::reverse(path.begin(), path.end());
            if (!nodes.empty()) path.erase(path.begin());
            for (const Index v : path) inchain[v] = ci + 1;
            inchain[joints.front()] = 0;  // a closed chain returns to its first anchor
            nodes.insert(nodes.end(), path.begin(), path.end());
        }
        for (const Index v : touched) dcache[v] = -1.0;
        touched.clear();
        if (!ok) continue;
        if (c.closed && nodes.size() > 1 && nodes.back() == nodes.front()) nodes.pop_back();
        chain.nodes = nodes;
        chain.preserved = true;
        for (const Index v : nodes) {
            if (used[v] == 2) continue;
            used[v] = 1;
            target[v] = closest_point_on_polyline(mesh.points[v], c.points).point;
            has_target[v] = 1;
            r.constraint[v] = VertexConstraint::curve;
            r.curve_of_vertex[v] = ci;
        }
    }

    // (3) move, untangle with feature nodes locked, back off where still inverted
    std::vector<Point> old = mesh.points;
    for (Index v = 0; v < np; ++v)
        if (has_target[v]) mesh.points[v] = target[v];
    std::vector<Index> vh_first(np + 1, 0), vh;
    for (const Hex& hx : mesh.hexes)
        for (const Index v : hx) ++vh_first[v + 1];
    for (Index v = 0; v < np; ++v) vh_first[v + 1] += vh_first[v];
    vh.resize(vh_first[np]);
    {
        std::vector<Index> fill(vh_first.begin(), vh_first.end() - 1);
        for (Index hI = 0; hI < mesh.num_hexes(); ++hI)
            for (const Index v : mesh.hexes[hI]) vh[fill[v]++] = hI;
    }
    auto sj = [&](Index hI) { return scaled_jacobian(mesh.corners(hI)); };
    auto count_inverted = [&]() {
        Index n = 0;
        for (Index hI = 0; hI < mesh.num_hexes(); ++hI) n += sj(hI) <= 0 ? 1 : 0;
        return n;
    };
    std::vector<std::uint8_t> locked = r.locked();
    if (opt.untangle && count_inverted() > 0) {
        UntangleOptions uo;
        uo.locked = locked;
        uo.threads = opt.threads;
        uo.max_seconds = opt.max_seconds;
        untangle(mesh, surface, uo);
    }
    std::vector<std::uint8_t> backed(np, 0);
    for (int step = 0; step < opt.backoff_steps; ++step) {
        bool any = false;
        for (Index v = 0; v < np; ++v) {
            if (!has_target[v]) continue;
            bool bad = false;
            for (Index j = vh_first[v]; j < vh_first[v + 1] && !bad; ++j) bad = sj(vh[j]) <= 0;
            if (!bad) continue;
            mesh.points[v] = 0.5 * (mesh.points[v] + old[v]);
            backed[v] = 1;
            any = true;
        }
        if (!any) break;
        if (opt.untangle && count_inverted() > 0) {
            UntangleOptions uo;
            uo.locked = locked;
            uo.threads = opt.threads;
        uo.max_seconds = opt.max_seconds;
            untangle(mesh, surface, uo);
        }
    }
    // last resort: feature nodes still next to an inverted hex go back to where they were
    for (Index v = 0; v < np; ++v) {
        if (!has_target[v]) continue;
        bool bad = false;
        for (Index j = vh_first[v]; j < vh_first[v + 1] && !bad; ++j) bad = sj(vh[j]) <= 0;
        if (bad) mesh.points[v] = old[v], backed[v] = 1;
    }
    for (Index v = 0; v < np; ++v) r.feature_nodes_backed_off += backed[v];

    // (4) quality stage with feature nodes locked
    if (opt.improve) {
        ImproveOptions io;
        io.pillow = PillowMode::never;
        io.locked = locked;
        io.threads = opt.threads;
        io.max_seconds = opt.max_seconds;
        improve_quality(mesh, surface, io);
    }

    // report
    const double diag = surface.diagonal() > 0 ? surface.diagonal() : 1.0;
    for (std::size_t ci = 0; ci < fs.curves.size(); ++ci) {
        CurveChain& ch = r.chains[ci];
        if (!ch.preserved) { ch.hausdorff = std::numeric_limits<double>::infinity(); continue; }
        ++r.curves_preserved;
        std::vector<Point> cp;
        for (const Index v : ch.nodes) cp.push_back(mesh.points[v]);
        if (fs.curves[ci].closed && !cp.empty()) cp.push_back(cp.front());
        ch.hausdorff = detail::polyline_hausdorff(cp, fs.curves[ci].points, std::max(1, opt.hausdorff_samples));
        r.max_hausdorff = std::max(r.max_hausdorff, ch.hausdorff);
    }
    r.max_hausdorff_relative = r.max_hausdorff / diag;
    for (std::size_t i = 0; i < fs.corners.size(); ++i) {
        const Index v = r.corner_nodes[i];
        if (v != invalid_index && (mesh.points[v] - sm.points[fs.corners[i]]).norm() <= 1e-9 * diag) ++r.corners_matched;
    }
    r.min_scaled_jacobian = mesh.hexes.empty() ? 0.0 : 1.0;
    for (Index hI = 0; hI < mesh.num_hexes(); ++hI) {
        const double q = sj(hI);
        r.min_scaled_jacobian = std::min(r.min_scaled_jacobian, q);
        r.inverted_after += q <= 0 ? 1 : 0;
    }
    // hexes needing feature pillowing
    std::vector<Index> quad_patch(mesh.boundary.size(), invalid_index);
    for (std::size_t q = 0; q < mesh.boundary.size(); ++q) {
        const Quad& n = mesh.boundary[q].nodes;
        const Point ctr = 0.25 * (mesh.points[n[0]] + mesh.points[n[1]] + mesh.points[n[2]] + mesh.points[n[3]]);
        const ClosestPoint cp = surface.closest_point(ctr);
        if (cp.triangle != invalid_index && cp.triangle < static_cast<Index>(fs.triangle_patch.size()))
            quad_patch[q] = fs.triangle_patch[cp.triangle];
    }
    {
        std::vector<std::pair<Index, Index>> hp;
        for (std::size_t q = 0; q < mesh.boundary.size(); ++q)
            if (mesh.boundary[q].hex != invalid_index && quad_patch[q] != invalid_index) hp.push_back({mesh.boundary[q].hex, quad_patch[q]});
        std::sort(hp.begin(), hp.end());
        Index last = invalid_index;
        for (std::size_t i = 1; i < hp.size(); ++i)
            if (hp[i] == hp[i - 1] && hp[i].first != last) ++r.hexes_over_patch, last = hp[i].first;
    }
    for (Index hI = 0; hI < mesh.num_hexes(); ++hI) {
        const Hex& hx = mesh.hexes[hI];
        Index cnt[12];
        Index cur[12];
        int m = 0;
        for (const auto& e : hex_topology::edges) {
            const Index a = hx[e[0]], b = hx[e[1]];
            Index ca = r.curve_of_vertex[a], cb = r.curve_of_vertex[b];
            const bool ka = r.constraint[a] == VertexConstraint::corner, kb = r.constraint[b] == VertexConstraint::corner;
            Index c = invalid_index;
            if (ca != invalid_index && (ca == cb || kb)) c = ca;
            else if (cb != invalid_index && ka) c = cb;
            if (c == invalid_index) continue;
            int k = 0;
            while (k < m && cur[k] != c) ++k;
            if (k == m) cur[m] = c, cnt[m++] = 0;
            ++cnt[k];
        }
        for (int k = 0; k < m; ++k)
            if (cnt[k] > 2) { ++r.hexes_over_curve; break; }
    }
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
}

HEXGEN_NAMESPACE_END
