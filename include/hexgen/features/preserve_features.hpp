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
//   1, 2, 4 mean boundary edges around the curve so that the path cannot short-cut it; no path there: the curve is
//   not preserved), nodes used by a previous curve or
//   by a corner are not reused (except the path's own ends); closed curves without corners get three or more anchors,
//   and a curve whose chain leaves part of it uncovered (or has none) is joined again through waypoints about
//   waypoint_spacing mean edges apart (paths join nearby curve points only);
//   (3) targets: corners at the corner, chain nodes of open curves at increasing arc length along the curve
//   (their projections, kept in order and apart), of closed curves at their projection; (4) guarded moves: each
//   feature node goes to its target, its free neighbours following (interior fully, boundary by half and back
//   onto the surface), when every hex around keeps a scaled Jacobian >= min(its value on entry,
//   max(quality_floor, the mesh minimum on entry)), else half or a quarter of the way, else not; passes alternate with improve_quality on the vertices near the
//   features, feature nodes locked; at the end the vertices of any hex below that bound go back to their entry
//   positions. No hex gets inverted and the mesh's minimum scaled Jacobian never drops; nodes refused
//   everywhere stay short of their curve.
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
#include "../boundary/detail/hex_adjacency.hpp"
#include "../geometry/polyline_projection.hpp"
#include "../geometry/surface_index.hpp"
#include "../quality/curve_slide.hpp"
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
    double waypoint_spacing = 4.0;  ///< when the chain between the ends leaves a curve point farther than
                                    ///< waypoint_coverage mean edges from it, or none is found, the path goes through
                                    ///< waypoints on the curve about this x mean boundary edge apart (<= 0: never). Default 4.
    double waypoint_coverage = 2.0; ///< see waypoint_spacing. Default 2.
    double corner_window = 0.5;     ///< corner candidates: within this x mean boundary edge of the nearest node. Default 0.5.
    double quality_floor = 0.05;    ///< a move may lower a hex's scaled Jacobian down to max(this, the mesh minimum on
                                    ///< entry), never below (nor below the hex's own entry value if that is lower).
                                    ///< So the mesh minimum never drops. Default 0.05.
    double floor_cap = 1.0;         ///< the bound max(quality_floor, mesh minimum) is at most this: hexes above it may
                                    ///< go down to it even when the mesh minimum is higher. Default 1 (no cap).
    bool floor_everywhere = false;  ///< every hex a move touches must end at >= quality_floor, also one that was below
                                    ///< it (or inverted) on entry: for a mesh that is smoothed afterwards with the
                                    ///< feature vertices locked, which could not repair such a hex. Default off.
    int flow_iterations = 3;        ///< geometric-flow sweeps of each locked quality pass. Default 3.
    int optimize_passes = 3;        ///< worst-hex optimisation passes (hexes below 0.3) of each quality pass. Default 3.
    int move_passes = 2;            ///< guarded-move passes over the feature nodes per round. Default 2.
    int move_rounds = 2;            ///< rounds of (passes, locked quality stage). Default 2.
    bool improve = true;            ///< run improve_quality afterwards with feature nodes locked (no pillowing). Default on.
    bool slide = false;             ///< in that quality stage the chain nodes already on their curve slide along it
                                    ///< (quality/curve_slide.hpp) instead of staying fixed; their targets follow. Default off.
    int hausdorff_samples = 4;      ///< samples per segment (both polylines) for the Hausdorff distance. Default 4.
    int threads = 0;                ///< threads for the quality calls (<= 0: all hardware threads). Default 0.
    double max_seconds = 20.0;      ///< safety-net time budget of each untangle / quality call (<= 0: none). Default 20.
    bool monotone_targets = true;   ///< open chains: nodes at increasing arc length along the curve. Default on.
    double min_gap = 0.25;          ///< ... at least this x (curve length / chain edges) apart. Default 0.25.
    int drag_rings = 1;             ///< 1: the free neighbours of a moved feature node follow it (interior fully,
                                    ///< boundary by half, back onto the surface); 0: none. Default 1.
    bool place = true;              ///< move the feature nodes (off: only find corners, chains and constraints; the
                                    ///< report's distances and quality are then not measured). Default on.
    int quality_rings = 3;          ///< the quality stage moves only vertices within this many rings of a feature
                                    ///< node (<= 0: all). Default 3.
};

/// One preserved curve.
struct CurveChain {
    std::vector<Index> nodes;     ///< mesh vertices in curve order (closed curves: first not repeated)
    bool preserved = false;       ///< a chain joins the curve's joint points
    double hausdorff = 0.0;       ///< two-sided Hausdorff distance curve <-> chain (world units; inf if not preserved)
    double target_hausdorff = 0.0;  ///< the same for the chain with every node at its target (what the path alone
                                    ///< allows: hausdorff > target_hausdorff means moves were refused)
    Index nodes_short = 0;        ///< chain nodes left short of their target (moves refused by the quality guard)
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
    double seconds_match = 0.0;           ///< corner matching and chains
    double seconds_move = 0.0;            ///< moving, untangling, backing off
    double seconds_improve = 0.0;         ///< the locked quality stage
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

/// A CurveSlide holding every curve of fs under its index in fs.curves (a curve of fewer than two points as a
/// point), with no vertex sliding yet: the callers set the chain nodes that slide (CurveSlide::set).
inline CurveSlide curve_slide_of(const FeatureSet& fs) {
    CurveSlide cs;
    for (const FeatureCurve& c : fs.curves)
        cs.add_curve(c.points.size() >= 2 ? c.points
                                          : std::vector<Point>(2, c.points.empty() ? Point(Point::Zero()) : c.points.front()));
    return cs;
}

/// Measures again, after the mesh points changed (e.g. moves undone): per-chain Hausdorff distances, nodes short
/// of their curve, corners matched, inverted hexes and the minimum scaled Jacobian. Chains and constraints stay.
inline void update_feature_report(FeatureReport& r, const HexMesh& mesh, const SurfaceIndex& surface, const FeatureSet& fs,
                                  const PreserveOptions& opt = {}) {
    const double diag = surface.diagonal() > 0 ? surface.diagonal() : 1.0;
    const double eps = 1e-12 * diag;
    r.max_hausdorff = 0;
    for (std::size_t ci = 0; ci < fs.curves.size() && ci < r.chains.size(); ++ci) {
        CurveChain& ch = r.chains[ci];
        if (!ch.preserved) continue;
        std::vector<Point> cp;
        ch.nodes_short = 0;
        for (const Index v : ch.nodes) {
            cp.push_back(mesh.points[v]);
            if (r.constraint[v] == VertexConstraint::curve)
                ch.nodes_short += closest_point_on_polyline(mesh.points[v], fs.curves[ci].points).distance > 1e3 * eps ? 1 : 0;
        }
        if (fs.curves[ci].closed && !cp.empty()) cp.push_back(cp.front());
        ch.hausdorff = detail::polyline_hausdorff(cp, fs.curves[ci].points, std::max(1, opt.hausdorff_samples));
        r.max_hausdorff = std::max(r.max_hausdorff, ch.hausdorff);
    }
    r.max_hausdorff_relative = r.max_hausdorff / diag;
    r.corners_matched = 0;
    const SurfaceMesh& sm = surface.surface();
    for (std::size_t i = 0; i < fs.corners.size() && i < r.corner_nodes.size(); ++i) {
        const Index v = r.corner_nodes[i];
        if (v != invalid_index && (mesh.points[v] - sm.points[fs.corners[i]]).norm() <= 1e-9 * diag) ++r.corners_matched;
    }
    r.min_scaled_jacobian = mesh.hexes.empty() ? 0.0 : 1.0;
    r.inverted_after = 0;
    for (Index hI = 0; hI < mesh.num_hexes(); ++hI) {
        const double q = scaled_jacobian(mesh.corners(hI));
        r.min_scaled_jacobian = std::min(r.min_scaled_jacobian, q);
        r.inverted_after += q <= 0 ? 1 : 0;
    }
}

/// The chains and corner nodes of a FeatureReport, in the form preserve_features takes them back.
inline FeatureChains chains_of(const FeatureReport& r) {
    FeatureChains c;
    c.corner_nodes = r.corner_nodes;
    for (const CurveChain& ch : r.chains) c.chains.push_back(ch.preserved ? ch.nodes : std::vector<Index>{});
    return c;
}

inline FeatureReport preserve_features(HexMesh& mesh, const SurfaceIndex& surface, const FeatureSet& fs,
                                       const PreserveOptions& opt = {}, const FeatureChains* given = nullptr) {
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

    // curves, longest first
    std::vector<Index> order(fs.curves.size());
    std::iota(order.begin(), order.end(), 0);
    std::vector<double> len(fs.curves.size());
    for (std::size_t i = 0; i < len.size(); ++i) len[i] = fs.curves[i].length();
    std::stable_sort(order.begin(), order.end(), [&](Index a, Index b) { return len[a] > len[b]; });
    bool use_given = given != nullptr && given->corner_nodes.size() == fs.corners.size() && given->chains.size() == fs.curves.size();
    if (use_given)
        for (const std::vector<Index>& ch : given->chains)
            for (const Index v : ch) use_given = use_given && v >= 0 && v < np;
    if (use_given) {
        // (1, 2) the chains found before: corners at their corner, chain nodes projected onto their curve
        r.corner_nodes = given->corner_nodes;
        for (std::size_t i = 0; i < fs.corners.size(); ++i) {
            const Index v = r.corner_nodes[i];
            if (v == invalid_index || v < 0 || v >= np) { r.corner_nodes[i] = invalid_index; continue; }
            used[v] = 2;
            target[v] = sm.points[fs.corners[i]];
            has_target[v] = 1;
            r.constraint[v] = VertexConstraint::corner;
        }
        for (const Index ci : order) {
            const std::vector<Index>& nodes = given->chains[ci];
            if (nodes.empty() || fs.curves[ci].points.size() < 2) continue;
            r.chains[ci].nodes = nodes;
            r.chains[ci].preserved = true;
            for (const Index v : nodes) {
                if (used[v] == 2) continue;
                used[v] = 1;
                target[v] = closest_point_on_polyline(mesh.points[v], fs.curves[ci].points).point;
                has_target[v] = 1;
                r.constraint[v] = VertexConstraint::curve;
                r.curve_of_vertex[v] = ci;
            }
        }
    } else {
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
        // joint points: the curve's ends (corners) or, for a closed curve, anchors; between them waypoints, the
        // nearest free boundary nodes of curve points every waypoint_spacing mean edges of arc length, so that
        // each shortest path joins two nearby points of the curve (measured on anchor_dense: a curve whose two
        // ends are 0.5% of the diagonal apart took the short way, 7.6%; a curve from a corner back to the same
        // corner had no path at all)
        std::vector<double> cum(c.points.size(), 0.0);
        for (std::size_t k = 1; k < c.points.size(); ++k) cum[k] = cum[k - 1] + (c.points[k] - c.points[k - 1]).norm();
        auto at_arc = [&](double sa) {
            const std::size_t k = static_cast<std::size_t>(std::clamp<std::ptrdiff_t>(
                std::upper_bound(cum.begin(), cum.end(), sa) - cum.begin() - 1, 0, static_cast<std::ptrdiff_t>(cum.size()) - 2));
            const double seg = cum[k + 1] - cum[k];
            const double t = seg > 0 ? std::clamp((sa - cum[k]) / seg, 0.0, 1.0) : 0.0;
            return Point(c.points[k] + t * (c.points[k + 1] - c.points[k]));
        };
        std::vector<Index> joints, waypoints;
        auto add_waypoint = [&](double sa) {
            const Point p = at_arc(sa);
            const Index v = nearest_free(p);
            if (v == invalid_index || (mesh.points[v] - p).norm() > 2 * h) return;
            if (!joints.empty() && joints.back() == v) return;
            joints.push_back(v);
            used[v] = 1;  // keeps waypoints apart, and paths off the later ones
            waypoints.push_back(v);
        };
        // first the ends (closed: 3 anchors) alone; when that chain leaves part of the curve uncovered (a U-shaped
        // curve whose ends are close takes the short way) or no chain is found, again through waypoints
        std::vector<Index> nodes, plain;
        bool ok = false;
        for (int attempt = 0; attempt < 2 && !ok; ++attempt) {
            const bool use_waypoints = attempt == 1;
            if (use_waypoints && !(opt.waypoint_spacing > 0)) break;
            joints.clear();
            waypoints.clear();
            const int nseg = use_waypoints ? std::max(1, static_cast<int>(std::lround(len[ci] / (opt.waypoint_spacing * h)))) : 1;
            if (!c.closed) {
                const Index a = corner_slot[c.vertices.front()], b = corner_slot[c.vertices.back()];
                const Index ja = a != invalid_index ? r.corner_nodes[a] : nearest_free(c.points.front());
                const Index jb = b != invalid_index ? r.corner_nodes[b] : nearest_free(c.points.back());
                joints.push_back(ja);
                for (int k = 1; k < nseg; ++k) add_waypoint(len[ci] * k / nseg);
                if (joints.size() > 1 && joints.back() == jb) joints.pop_back();
                joints.push_back(jb);
            } else {
                const int n = std::max(3, nseg);
                for (int k = 0; k < n; ++k) add_waypoint(len[ci] * k / n);
                if (joints.size() >= 2) joints.push_back(joints.front());
            }
            ok = joints.size() >= 2;
            for (const Index v : joints) ok = ok && v != invalid_index;
            nodes.clear();
            for (std::size_t s = 0; ok && s + 1 < joints.size(); ++s) {
                const Index src = joints[s], dst = joints[s + 1];
                if (src == dst) { ok = false; break; }
                // Dijkstra inside a corridor around the curve (1, 2, 4 mean edges; no chain beyond: a path farther
                // away would not represent the curve)
                bool reached = false;
                for (const double rf : {1.0, 2.0, 4.0}) {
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
            for (const Index v : waypoints) used[v] = 0;  // chain nodes are marked again below
            for (const Index v : nodes) inchain[v] = 0;   // a second attempt starts clean
            if (ok && !use_waypoints && opt.waypoint_spacing > 0) {
                // coverage: every curve point (vertices and midpoints) within waypoint_coverage mean edges of the chain
                std::vector<Point> cp;
                for (const Index v : nodes) cp.push_back(mesh.points[v]);
                if (c.closed && !cp.empty()) cp.push_back(cp.front());
                double worst = 0;
                for (std::size_t k = 0; k < c.points.size(); ++k) {
                    worst = std::max(worst, closest_point_on_polyline(c.points[k], cp).distance);
                    if (k + 1 < c.points.size())
                        worst = std::max(worst, closest_point_on_polyline(Point(0.5 * (c.points[k] + c.points[k + 1])), cp).distance);
                }
                if (worst > opt.waypoint_coverage * h) plain = nodes, ok = false;
            }
        }
        if (!ok && !plain.empty()) nodes = plain, ok = true;  // the waypoints found no chain: the plain one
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

    }  // chains searched

    // (3a) open chains: targets at monotone arc-length positions along the curve (projections of neighbouring
    // chain nodes may otherwise cross or coincide, which folds the quads between them)
    if (opt.monotone_targets)
        for (std::size_t ci = 0; ci < fs.curves.size(); ++ci) {
            const FeatureCurve& c = fs.curves[ci];
            const std::vector<Index>& nodes = r.chains[ci].nodes;
            if (!r.chains[ci].preserved || c.closed || nodes.size() < 3 || c.points.size() < 2) continue;
            std::vector<double> cum(c.points.size(), 0.0);
            for (std::size_t k = 1; k < c.points.size(); ++k) cum[k] = cum[k - 1] + (c.points[k] - c.points[k - 1]).norm();
            const double L = cum.back();
            if (!(L > 0)) continue;
            const std::size_t n = nodes.size();
            std::vector<double> sp(n);
            sp[0] = 0, sp[n - 1] = L;
            for (std::size_t i = 1; i + 1 < n; ++i) {
                const CurvePoint q = closest_point_on_polyline(mesh.points[nodes[i]], c.points);
                sp[i] = cum[q.segment] + q.t * (cum[q.segment + 1] - cum[q.segment]);
            }
            const double gap = opt.min_gap * L / static_cast<double>(n - 1);
            for (std::size_t i = 1; i + 1 < n; ++i) sp[i] = std::max(sp[i], sp[i - 1] + gap);
            for (std::size_t i = n - 2; i >= 1; --i) sp[i] = std::min(sp[i], sp[i + 1] - gap);
            bool mono = true;
            for (std::size_t i = 1; i < n; ++i) mono = mono && sp[i] > sp[i - 1];
            if (!mono)
                for (std::size_t i = 1; i + 1 < n; ++i) sp[i] = L * static_cast<double>(i) / static_cast<double>(n - 1);
            for (std::size_t i = 1; i + 1 < n; ++i) {
                const Index v = nodes[i];
                if (used[v] == 2) continue;
                const std::size_t k = static_cast<std::size_t>(
                    std::clamp<std::ptrdiff_t>(std::upper_bound(cum.begin(), cum.end(), sp[i]) - cum.begin() - 1, 0,
                                               static_cast<std::ptrdiff_t>(cum.size()) - 2));
                const double seg = cum[k + 1] - cum[k];
                const double t = seg > 0 ? std::clamp((sp[i] - cum[k]) / seg, 0.0, 1.0) : 0.0;
                target[v] = c.points[k] + t * (c.points[k + 1] - c.points[k]);
            }
        }

    // (3) guarded moves: each feature node goes to its target (its interior neighbours follow, boundary
    // neighbours follow by half and return to the surface; or without them) when every hex around stays at
    // least bound_of(hex); else half / quarter of the way; else it stays. Passes alternate with the locked
    // quality stage (4), so that nodes refused at first move later. No hex is ever inverted and the mesh
    // minimum never drops.
    const auto t_move = std::chrono::steady_clock::now();
    r.seconds_match = std::chrono::duration<double>(t_move - t0).count();
    if (!opt.place) {  // chains and constraints only
        r.seconds = r.seconds_match;
        return r;
    }
    const std::vector<Point> old = mesh.points;
    // vertex neighbours over hex edges (CSR), vertex -> hexes (CSR)
    std::vector<Index> nb_first(np + 1, 0), nb;
    {
        std::vector<std::array<Index, 2>> he;
        he.reserve(mesh.hexes.size() * 12);
        for (const Hex& hx : mesh.hexes)
            for (const auto& e : hex_topology::edges) {
                const Index a = hx[e[0]], b = hx[e[1]];
                he.push_back({std::min(a, b), std::max(a, b)});
            }
        std::sort(he.begin(), he.end());
        he.erase(std::unique(he.begin(), he.end()), he.end());
        for (const auto& e : he) ++nb_first[e[0] + 1], ++nb_first[e[1] + 1];
        for (Index v = 0; v < np; ++v) nb_first[v + 1] += nb_first[v];
        nb.resize(nb_first[np]);
        std::vector<Index> fill(nb_first.begin(), nb_first.end() - 1);
        for (const auto& e : he) nb[fill[e[0]]++] = e[1], nb[fill[e[1]]++] = e[0];
    }
    const detail::VertexHexes vh = detail::vertex_hexes(mesh);
    auto sj = [&](Index hI) { return scaled_jacobian(mesh.corners(hI)); };
    // quality bound: a hex may end at min(its value on entry, max(quality_floor, the mesh minimum on entry)),
    // never lower, so the mesh minimum never drops
    std::vector<double> entry_sj(mesh.hexes.size());
    double min_on_entry = std::numeric_limits<double>::infinity();
    for (Index hI = 0; hI < mesh.num_hexes(); ++hI) entry_sj[hI] = sj(hI), min_on_entry = std::min(min_on_entry, entry_sj[hI]);
    const double floor_bound = std::min(std::max(opt.quality_floor, min_on_entry), opt.floor_cap);
    auto bound_of = [&](Index hI) {
        return (opt.floor_everywhere ? opt.quality_floor : std::min(entry_sj[hI], floor_bound)) - 1e-12;
    };
    const std::vector<std::uint8_t> locked = r.locked();
    std::vector<Index> order_nodes;  // corners first, then chain nodes in curve order (longest curves first)
    for (const Index v : r.corner_nodes)
        if (v != invalid_index) order_nodes.push_back(v);
    for (const Index ci : order)
        for (const Index v : r.chains[ci].nodes)
            if (has_target[v] && r.constraint[v] == VertexConstraint::curve) order_nodes.push_back(v);
    const double eps = 1e-12 * (surface.diagonal() > 0 ? surface.diagonal() : 1.0);
    std::vector<Index> moved, hexes_touched;
    std::vector<Point> saved;
    std::vector<Index> hstamp(mesh.hexes.size(), 0);
    Index hstamp_id = 0;
    auto try_move = [&](Index v) -> bool {
        const Vec3 full = target[v] - mesh.points[v];
        if (full.norm() <= eps) return true;
        // the vertices that move and the hexes they touch
        moved.assign(1, v);
        for (Index j = nb_first[v]; j < nb_first[v + 1]; ++j) {
            const Index w = nb[j];
            if (!locked[w] && opt.drag_rings > 0) moved.push_back(w);
        }
        ++hstamp_id;
        hexes_touched.clear();
        for (const Index x : moved)
            for (const Index h : vh.of(x))
                if (hstamp[h] != hstamp_id) hstamp[h] = hstamp_id, hexes_touched.push_back(h);
        saved.clear();
        for (const Index x : moved) saved.push_back(mesh.points[x]);
        for (const double f : {1.0, 0.5, 0.25})
            for (const bool drag : {true, false}) {
                if (drag && moved.size() == 1) continue;
                const Vec3 d = f * full;
                mesh.points[v] = saved[0] + d;
                for (std::size_t k = 1; k < moved.size(); ++k) {
                    const Index x = moved[k];
                    if (!drag) mesh.points[x] = saved[k];
                    else if (r.constraint[x] == VertexConstraint::surface)
                        mesh.points[x] = surface.closest_point(Point(saved[k] + 0.5 * d)).point;
                    else
                        mesh.points[x] = saved[k] + d;
                }
                bool ok = true;
                for (const Index hI : hexes_touched) {
                    const double q = sj(hI);
                    if (!(q > 0) || q < bound_of(hI)) { ok = false; break; }
                }
                if (ok) return f == 1.0;
            }
        for (std::size_t k = 0; k < moved.size(); ++k) mesh.points[moved[k]] = saved[k];
        return false;
    };
    auto improve_locked = [&]() {
        ImproveOptions io;
        io.pillow = PillowMode::never;
        io.locked = locked;
        if (opt.quality_rings > 0) {
            std::vector<int> depth(np, -1);
            std::vector<Index> front;
            for (Index v = 0; v < np; ++v)
                if (has_target[v]) depth[v] = 0, front.push_back(v);
            for (int k = 1; k <= opt.quality_rings && !front.empty(); ++k) {
                std::vector<Index> next;
                for (const Index u : front)
                    for (Index j = nb_first[u]; j < nb_first[u + 1]; ++j)
                        if (depth[nb[j]] < 0) depth[nb[j]] = k, next.push_back(nb[j]);
                front = std::move(next);
            }
            for (Index v = 0; v < np; ++v)
                if (depth[v] < 0) io.locked[v] = 1;
        }
        io.flow.iterations = opt.flow_iterations;
        io.polish_iterations = 0;
        io.optimize.threshold = 0.3;
        io.optimize.max_passes = opt.optimize_passes;
        io.threads = opt.threads;
        io.max_seconds = opt.max_seconds;
        // chain nodes on their curve slide along it (not corners, not the nodes still short of it)
        CurveSlide cs;
        if (opt.slide) {
            cs = curve_slide_of(fs);
            for (const Index v : order_nodes)
                if (r.constraint[v] == VertexConstraint::curve && r.curve_of_vertex[v] != invalid_index &&
                    (mesh.points[v] - target[v]).norm() <= eps)
                    cs.set(v, r.curve_of_vertex[v]);
            if (!cs.empty()) io.slide = &cs;
        }
        improve_quality(mesh, surface, io);
        // a node that slid keeps its new place on the curve: it is its target from now on
        if (io.slide)
            for (Index v = 0; v < np; ++v)
                if (cs.slides(v)) target[v] = mesh.points[v];
    };
    double t_improve = 0;
    for (int round = 0; round < std::max(1, opt.move_rounds); ++round) {
        Index left = 0;
        for (int pass = 0; pass < std::max(1, opt.move_passes); ++pass) {
            left = 0;
            for (const Index v : order_nodes) left += try_move(v) ? 0 : 1;
            if (left == 0) break;
        }
        if (opt.improve) {
            const auto ti = std::chrono::steady_clock::now();
            improve_locked();
            t_improve += std::chrono::duration<double>(std::chrono::steady_clock::now() - ti).count();
        }
        if (left == 0) break;
    }
    // guard: hexes that ended below min(quality_floor, the mesh minimum on entry) get their vertices back
    // (the entry positions satisfy the bound, so this ends)
    for (int round = 0; round < 64; ++round) {
        bool any = false;
        for (Index hI = 0; hI < mesh.num_hexes(); ++hI) {
            const double q = sj(hI);
            if (q > 0 && q >= bound_of(hI)) continue;
            for (const Index v : mesh.hexes[hI])
                if (mesh.points[v] != old[v]) mesh.points[v] = old[v], any = true;
        }
        if (!any) break;
    }
    for (const Index v : order_nodes)
        if ((mesh.points[v] - target[v]).norm() > eps) ++r.feature_nodes_backed_off;
    r.seconds_improve = t_improve;
    r.seconds_move = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_move).count() - t_improve;
    (void)old;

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
        cp.clear();
        for (const Index v : ch.nodes) {
            cp.push_back(has_target[v] ? target[v] : mesh.points[v]);
            ch.nodes_short += (mesh.points[v] - cp.back()).norm() > eps ? 1 : 0;
        }
        if (fs.curves[ci].closed && !cp.empty()) cp.push_back(cp.front());
        ch.target_hausdorff = detail::polyline_hausdorff(cp, fs.curves[ci].points, std::max(1, opt.hausdorff_samples));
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
