// hexgen/quality/detail/smooth_common.hpp (private)
// Shared machinery of the quality-improvement stages (untangle, geometric flow, optimisation, improve):
//
//   SmoothTopology   vertex -> hex CSR, boundary flags, vertex -> boundary-quad CSR and a greedy vertex
//                    colouring (two vertices of one hex never share a colour), built once per topology.
//   hex_min_quality  the nine Verdict scaled-Jacobian samples of a hex, reduced to their minimum (and,
//                    optionally, to a soft minimum); a degenerate hex counts as -1.
//   LocalContext     evaluates a vertex at a trial position over its incident hexes only, and runs the
//                    local "soft-min ascent" optimiser shared by untangling and optimisation-based smoothing.
//   colour passes    run a per-vertex update colour by colour; within a colour vertices share no hex, so the
//                    parallel update is race-free and the result does not depend on the thread count.
//   Surface traits   a surface projector needs `closest_point(p)` returning something with `.point`; when it
//                    also has `triangle_normal(cp.triangle)` that normal is the fallback tangent-plane normal.
#pragma once
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <utility>
#include <vector>

#include "../../core/error.hpp"
#include "../../core/hex_mesh.hpp"
#include "../../core/hex_topology.hpp"
#include "../../core/parallel.hpp"
#include "../curve_slide.hpp"
#include "../scaled_jacobian.hpp"

HEXGEN_NAMESPACE_BEGIN

/// Quality of a mesh at one moment (scaled Jacobian, Verdict definition).
struct QualityStats {
    Index hexes = 0;          ///< number of hexes
    double min = 0.0;         ///< minimum scaled Jacobian (0 for an empty mesh)
    double mean = 0.0;        ///< mean scaled Jacobian
    Index inverted = 0;       ///< hexes with scaled Jacobian <= 0 (a corner or centre Jacobian <= 0)
    Index degenerate = 0;     ///< hexes with a zero-length edge or principal axis (also counted as inverted)
    Index below_0_2 = 0;      ///< hexes with scaled Jacobian < 0.2
    Index below_0_5 = 0;      ///< hexes with scaled Jacobian < 0.5
};

namespace detail {

// ----------------------------------------------------------------------------------------------------------
// per-hex quality

/// Minimum of the nine normalised Jacobian samples of Verdict's scaled Jacobian; -1 when degenerate.
/// `sink(q)` is called with each of the nine samples (for soft minima).
template <class Sink>
inline double hex_min_quality(const std::array<Point, 8>& P, Sink&& sink) {
    double m = 1.0;
    auto take = [&](const Vec3& a, const Vec3& b, const Vec3& c) {
        const double la = a.squaredNorm(), lb = b.squaredNorm(), lc = c.squaredNorm();
        double q;
        if (la <= degenerate_length_sq || lb <= degenerate_length_sq || lc <= degenerate_length_sq) q = -1.0;
        else q = a.dot(b.cross(c)) / std::sqrt(la * lb * lc);
        sink(q);
        m = std::min(m, q);
    };
    for (int c = 0; c < 8; ++c) {
        const auto& n = hex_topology::corner_neighbors[c];
        take(P[n[0]] - P[c], P[n[1]] - P[c], P[n[2]] - P[c]);
    }
    take((P[1] - P[0]) + (P[2] - P[3]) + (P[5] - P[4]) + (P[6] - P[7]),
         (P[3] - P[0]) + (P[2] - P[1]) + (P[7] - P[4]) + (P[6] - P[5]),
         (P[4] - P[0]) + (P[5] - P[1]) + (P[6] - P[2]) + (P[7] - P[3]));
    return m;
}
inline double hex_min_quality(const std::array<Point, 8>& P) {
    return hex_min_quality(P, [](double) {});
}

/// Minimum of the nine unnormalised Jacobian samples (corner determinants, centre determinant / 64) divided
/// by `scale` (e.g. the cube of the local edge length). Each sample is an affine function of any one
/// corner, so a soft minimum of them is concave in a vertex position: the untangling objective.
template <class Sink>
inline double hex_min_jacobian(const std::array<Point, 8>& P, double inv_scale, Sink&& sink) {
    double m = std::numeric_limits<double>::infinity();
    auto take = [&](double q) {
        q *= inv_scale;
        sink(q);
        m = std::min(m, q);
    };
    for (int c = 0; c < 8; ++c) {
        const auto& n = hex_topology::corner_neighbors[c];
        take((P[n[0]] - P[c]).dot((P[n[1]] - P[c]).cross(P[n[2]] - P[c])));
    }
    const Vec3 x1 = (P[1] - P[0]) + (P[2] - P[3]) + (P[5] - P[4]) + (P[6] - P[7]);
    const Vec3 x2 = (P[3] - P[0]) + (P[2] - P[1]) + (P[7] - P[4]) + (P[6] - P[5]);
    const Vec3 x3 = (P[4] - P[0]) + (P[5] - P[1]) + (P[6] - P[2]) + (P[7] - P[3]);
    take(x1.dot(x2.cross(x3)) / 64.0);
    return m;
}

/// Scaled Jacobian of every hex (degenerate: -1), in parallel.
inline void all_hex_quality(const HexMesh& m, std::vector<double>& q, int threads) {
    q.resize(m.hexes.size());
    parallel_for(m.hexes.size(), threads, [&](std::size_t h) { q[h] = hex_min_quality(m.corners(static_cast<Index>(h))); }, 4096);
}

/// Summary statistics of a per-hex quality vector (degenerate hexes carry -1 and are counted via jac).
inline QualityStats stats_of(const HexMesh& m, int threads) {
    QualityStats s;
    s.hexes = m.num_hexes();
    if (m.hexes.empty()) return s;
    std::vector<HexJacobian> j(m.hexes.size());
    parallel_for(m.hexes.size(), threads, [&](std::size_t h) { j[h] = hex_jacobian(m.corners(static_cast<Index>(h))); }, 4096);
    double sum = 0.0, mn = std::numeric_limits<double>::infinity();
    for (const HexJacobian& x : j) {
        const double v = x.scaled_jacobian;
        sum += v;
        mn = std::min(mn, v);
        if (x.degenerate) ++s.degenerate;
        if (x.degenerate || v <= 0.0) ++s.inverted;
        if (v < 0.2) ++s.below_0_2;
        if (v < 0.5) ++s.below_0_5;
    }
    s.min = mn;
    s.mean = sum / static_cast<double>(j.size());
    return s;
}

// ----------------------------------------------------------------------------------------------------------
// topology

struct SmoothTopology {
    std::vector<Index> v2h_offset, v2h;     ///< CSR: hexes incident to each vertex
    std::vector<Index> v2q_offset, v2q;     ///< CSR: boundary quads (indices into mesh.boundary) at each vertex
    std::vector<std::uint8_t> on_boundary;  ///< 1 for a vertex of a boundary quad
    std::vector<std::int32_t> color;        ///< greedy colour, -1 for a vertex used by no hex
    int num_colors = 0;

    Index valence(Index v) const { return v2h_offset[v + 1] - v2h_offset[v]; }
};

/// Builds the topology of a mesh whose boundary quads are in mesh.boundary.
inline SmoothTopology build_topology(const HexMesh& m) {
    SmoothTopology t;
    const Index n = m.num_points();
    t.v2h_offset.assign(n + 1, 0);
    for (const Hex& h : m.hexes)
        for (Index v : h) {
            if (v < 0 || v >= n) throw Error("hex corner index out of range", {"", -1, -1, v});
            ++t.v2h_offset[v + 1];
        }
    for (Index v = 0; v < n; ++v) t.v2h_offset[v + 1] += t.v2h_offset[v];
    t.v2h.resize(t.v2h_offset[n]);
    {
        std::vector<Index> fill(t.v2h_offset.begin(), t.v2h_offset.end() - 1);
        for (Index h = 0; h < m.num_hexes(); ++h)
            for (Index v : m.hexes[h]) t.v2h[fill[v]++] = h;
    }
    t.on_boundary.assign(n, 0);
    t.v2q_offset.assign(n + 1, 0);
    for (const BoundaryQuad& q : m.boundary)
        for (Index v : q.nodes) {
            if (v < 0 || v >= n) throw Error("boundary quad index out of range", {"", -1, -1, v});
            ++t.v2q_offset[v + 1];
            t.on_boundary[v] = 1;
        }
    for (Index v = 0; v < n; ++v) t.v2q_offset[v + 1] += t.v2q_offset[v];
    t.v2q.resize(t.v2q_offset[n]);
    {
        std::vector<Index> fill(t.v2q_offset.begin(), t.v2q_offset.end() - 1);
        for (Index q = 0; q < static_cast<Index>(m.boundary.size()); ++q)
            for (Index v : m.boundary[q].nodes) t.v2q[fill[v]++] = q;
    }
    // greedy colouring in index order (deterministic)
    t.color.assign(n, -1);
    std::vector<Index> mark;
    for (Index v = 0; v < n; ++v) {
        if (t.v2h_offset[v] == t.v2h_offset[v + 1]) continue;
        for (Index k = t.v2h_offset[v]; k < t.v2h_offset[v + 1]; ++k)
            for (Index u : m.hexes[t.v2h[k]]) {
                const int c = t.color[u];
                if (c >= 0) {
                    if (c >= static_cast<int>(mark.size())) mark.resize(c + 1, -1);
                    mark[c] = v;
                }
            }
        int c = 0;
        while (c < static_cast<int>(mark.size()) && mark[c] == v) ++c;
        t.color[v] = c;
        t.num_colors = std::max(t.num_colors, c + 1);
    }
    return t;
}

/// The topology to use: `given` (built by the caller for this mesh, e.g. improve_quality shares one between its
/// steps; its sizes are checked against the mesh) or one built into `own`.
inline const SmoothTopology& use_topology(const HexMesh& m, const SmoothTopology* given, std::optional<SmoothTopology>& own) {
    if (!given) return own.emplace(build_topology(m));
    if (given->v2h_offset.size() != m.points.size() + 1 || given->v2h.size() != 8 * m.hexes.size() ||
        given->v2q.size() != 4 * m.boundary.size() || given->color.size() != m.points.size())
        throw Error("smoothing: the given topology does not belong to this mesh");
    return *given;
}

/// Makes sure mesh.boundary is filled (computes it when empty and the mesh has hexes).
inline void ensure_boundary(HexMesh& m) {
    if (m.boundary.empty() && !m.hexes.empty()) compute_boundary(m);
}

// ----------------------------------------------------------------------------------------------------------
// surfaces

template <class Surface>
inline Point surface_point(const Surface& s, const Point& p) {
    return Point(s.closest_point(p).point);
}

/// surface_point of every listed point, in parallel: one batch of closest points when the projector offers
/// closest_points (SurfaceIndex: Morton-ordered and seeded, the same points as one query each).
template <class Surface>
inline void surface_points(const Surface& s, const std::vector<Point>& pts, std::vector<Point>& out, int threads) {
    out.resize(pts.size());
    using Hit = decltype(s.closest_point(std::declval<const Point&>()));
    if constexpr (requires(std::span<const Point> in, std::span<Hit> hits) { s.closest_points(in, hits, threads); }) {
        std::vector<Hit> cp(pts.size());
        s.closest_points(std::span<const Point>(pts), std::span<Hit>(cp), threads);
        for (std::size_t i = 0; i < pts.size(); ++i) out[i] = Point(cp[i].point);
    } else {
        parallel_for(pts.size(), threads, [&](std::size_t i) { out[i] = surface_point(s, pts[i]); }, 256);
    }
}

/// Normal of the surface near p when the projector offers triangle_normal(triangle), else zero.
template <class Surface>
inline Vec3 surface_normal(const Surface& s, const Point& p) {
    if constexpr (requires { s.triangle_normal(s.closest_point(p).triangle); }) {
        const auto cp = s.closest_point(p);
        if (cp.triangle < 0) return Vec3::Zero();
        Vec3 n = s.triangle_normal(cp.triangle);
        const double l = n.norm();
        return l > 0 ? Vec3(n / l) : Vec3::Zero();
    } else {
        return Vec3::Zero();
    }
}

/// A surface projector that leaves points where they are (no surface): boundary vertices stay fixed.
struct NoSurface {
    struct Hit {
        Point point;
        Index triangle = -1;
    };
    Hit closest_point(const Point& p) const { return {p, -1}; }
};

// ----------------------------------------------------------------------------------------------------------
// deadline

struct Deadline {
    std::chrono::steady_clock::time_point end;
    bool enabled = false;
    static Deadline in_seconds(double s) {
        Deadline d;
        if (s > 0) {
            d.enabled = true;
            d.end = std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(s));
        }
        return d;
    }
    bool passed() const { return enabled && std::chrono::steady_clock::now() > end; }
};

// ----------------------------------------------------------------------------------------------------------
// local evaluation and optimisation of one vertex

/// Streaming soft minimum (log-sum-exp with temperature T, shifted by the running minimum so no exp
/// overflows) of the samples added; samples above `clip` count as `clip`.
struct SoftMin {
    double T;
    double clip = 1.0;
    double mn = std::numeric_limits<double>::infinity();
    double s = 0.0;
    void add(double q) {
        q = std::min(q, clip);
        if (q < mn) {
            s = (s == 0.0 ? 0.0 : s * std::exp(-T * (mn - q))) + 1.0;
            mn = q;
        } else {
            s += std::exp(-T * (q - mn));
        }
    }
    bool empty() const { return s == 0.0; }
    double value() const { return mn - std::log(s) / T; }
};

struct LocalEval {
    double min = 1.0;   ///< minimum scaled-Jacobian sample over the incident hexes
    double soft = 1.0;  ///< soft minimum (log-sum-exp with the given temperature)
    double mean = 1.0;  ///< mean scaled Jacobian of the incident hexes
    int inverted = 0;   ///< incident hexes whose minimum sample is <= 0
};

/// Running minimum, sum and inverted count of per-hex minima around a vertex, turned into a LocalEval.
struct HexMinima {
    double sum = 0.0, min = std::numeric_limits<double>::infinity();
    int inverted = 0;
    void add(double hq) {
        sum += hq;
        min = std::min(min, hq);
        inverted += hq <= 0.0;
    }
    /// soft = min (no soft minimum); the default LocalEval when there is no hex.
    LocalEval plain(std::size_t hexes) const {
        LocalEval e;
        if (hexes == 0) return e;
        e.min = min;
        e.soft = min;
        e.mean = sum / static_cast<double>(hexes);
        e.inverted = inverted;
        return e;
    }
    /// soft from the soft minimum of all samples; the default LocalEval when it saw none.
    LocalEval with_soft(const SoftMin& soft, std::size_t hexes) const {
        LocalEval e;
        if (soft.empty()) return e;
        e.min = min;
        e.soft = soft.value();
        e.mean = sum / static_cast<double>(hexes);
        e.inverted = inverted;
        return e;
    }
};

/// How a vertex may move.
enum class VertexMode : std::uint8_t {
    fixed,        ///< does not move
    free,         ///< moves in 3D
    on_surface,   ///< boundary vertex: moves in its tangent plane and is re-projected
    near_surface, ///< boundary vertex: moves in 3D, at most max_offset (x local edge length) off the surface
    on_curve      ///< locked vertex with a CurveSlide curve: moves along its curve's tangent and is put back on it
};

struct LocalOptParams {
    double temperature = 40.0;   ///< soft-min sharpness (samples lie in [-1, 1])
    int max_steps = 6;           ///< ascent steps per visit
    int line_search = 6;         ///< step halvings per ascent step
    double initial_step = 0.2;   ///< first trial step, times the local edge length
    double max_offset = 0.2;     ///< near_surface: max distance off the surface, times the local edge length
    double max_projection_jump = 0.5;  ///< on_surface: reject when projection moves the point by more (x edge length)
    double max_deviation = std::numeric_limits<double>::infinity();  ///< on_surface: bound of surface_deviation()
    double clip = 1.0;           ///< samples above this do not count in the soft minimum; a vertex whose
                                 ///< local minimum reaches it stops (protects the mean of good hexes)
    double significant = 1e-3;   ///< a move raising the minimum or the objective by less is applied but not
                                 ///< reported as a move (neighbours are not re-queued for it)
    double mean_weight = 0.0;    ///< objective = soft minimum + mean_weight x mean scaled Jacobian of the hexes
    bool per_hex_scale = true;   ///< untangle: Jacobians / (hex's mean edge)^3; false: / (vertex's mean edge)^3
    bool untangle = false;       ///< objective on Jacobians / L^3 (concave per vertex) and steps accepted when the
                                 ///< soft minimum rises; otherwise scaled Jacobians, accepted when the minimum rises
};

/// The hexes around one vertex gathered once per visit (their corner points, the vertex's corner in each) and,
/// per hex, the minimum of the four corner samples that do not involve the vertex: they do not change when it
/// moves, so evaluating a trial position costs the five samples that do (its corner, its three neighbours,
/// the centre). eval_plain() and edge_length() give exactly the values of LocalContext's functions of the same
/// name (same samples, same order of the sums), at about half the cost for repeated trials.
struct VertexStar {
    struct Item {
        std::array<Point, 8> P;
        int at = 0;                // corner of the vertex in this hex
        double fixed_min = 1.0;    // minimum of the corner samples not involving it
        std::array<double, 8> corner{};  // the corner samples not involving it (the others are filled per trial)
        double last = 1.0;         // eval_plain: this hex's minimum sample at the last evaluated position
        std::array<double, 9> trial{};  // eval_soft_if: the nine samples at the last trial (corners 0..7, centre)
    };
    std::vector<Item> items;
    Index v = -1;
    bool fixed_ready = false;      // the samples not involving the vertex are computed (gather_points defers them)

    static double corner_sample(const std::array<Point, 8>& P, int c) {
        const auto& n = hex_topology::corner_neighbors[c];
        const Vec3 a = P[n[0]] - P[c], b = P[n[1]] - P[c], cc = P[n[2]] - P[c];
        const double la = a.squaredNorm(), lb = b.squaredNorm(), lc = cc.squaredNorm();
        if (la <= degenerate_length_sq || lb <= degenerate_length_sq || lc <= degenerate_length_sq) return -1.0;
        return a.dot(b.cross(cc)) / std::sqrt(la * lb * lc);
    }
    static double centre_sample(const std::array<Point, 8>& P) {
        const Vec3 a = (P[1] - P[0]) + (P[2] - P[3]) + (P[5] - P[4]) + (P[6] - P[7]);
        const Vec3 b = (P[3] - P[0]) + (P[2] - P[1]) + (P[7] - P[4]) + (P[6] - P[5]);
        const Vec3 c = (P[4] - P[0]) + (P[5] - P[1]) + (P[6] - P[2]) + (P[7] - P[3]);
        const double la = a.squaredNorm(), lb = b.squaredNorm(), lc = c.squaredNorm();
        if (la <= degenerate_length_sq || lb <= degenerate_length_sq || lc <= degenerate_length_sq) return -1.0;
        return a.dot(b.cross(c)) / std::sqrt(la * lb * lc);
    }
    static bool near(int at, int c) {
        if (c == at) return true;
        for (int e : hex_topology::corner_neighbors[at])
            if (e == c) return true;
        return false;
    }

    void gather(const HexMesh& m, const SmoothTopology& t, Index vertex) {
        gather_points(m, t, vertex);
        compute_fixed();
    }
    /// Only the corner points of the hexes at the vertex (for callers that may stop before evaluating, e.g. the
    /// flow when the Laplacian move is too short); eval_plain / eval_soft compute the fixed samples first.
    void gather_points(const HexMesh& m, const SmoothTopology& t, Index vertex) {
        v = vertex;
        fixed_ready = false;
        items.resize(static_cast<std::size_t>(t.valence(v)));
        std::size_t i = 0;
        for (Index k = t.v2h_offset[v]; k < t.v2h_offset[v + 1]; ++k, ++i) {
            const Hex& h = m.hexes[t.v2h[k]];
            Item& it = items[i];
            for (int c = 0; c < 8; ++c) {
                it.P[c] = m.points[h[c]];
                if (h[c] == v) it.at = c;
            }
        }
    }
    /// The samples that do not involve the vertex (once per gather).
    void compute_fixed() {
        fixed_ready = true;
        for (Item& it : items) {
            it.fixed_min = 1.0;
            for (int c = 0; c < 8; ++c)
                if (!near(it.at, c)) {
                    it.corner[c] = corner_sample(it.P, c);
                    it.fixed_min = std::min(it.fixed_min, it.corner[c]);
                }
        }
    }
    /// Mean length of the hex edges at the vertex (as LocalContext::edge_length).
    double edge_length() const {
        double sum = 0.0;
        int cnt = 0;
        for (const Item& it : items)
            for (int e : hex_topology::corner_neighbors[it.at]) {
                sum += (it.P[e] - it.P[it.at]).norm();
                ++cnt;
            }
        return cnt ? sum / cnt : 0.0;
    }
    /// Min / mean / inverted count with the vertex at x (as LocalContext::eval_plain).
    /// Each hex's minimum is kept in Item::last (the same value as hex_min_quality of the hex with the vertex at x).
    /// With stop_below: returns as soon as a hex's minimum is below it (then only .min, that hex's value, is
    /// meaningful, and Item::last only up to it), for callers that reject such a position anyway.
    LocalEval eval_plain(const Point& x, double stop_below = -std::numeric_limits<double>::infinity()) {
        if (!fixed_ready) compute_fixed();
        HexMinima acc;
        for (Item& it : items) {
            it.P[it.at] = x;
            double hq = it.fixed_min;
            hq = std::min(hq, corner_sample(it.P, it.at));
            for (int e : hex_topology::corner_neighbors[it.at]) hq = std::min(hq, corner_sample(it.P, e));
            hq = std::min(hq, centre_sample(it.P));
            it.last = hq;
            if (hq < stop_below) {
                LocalEval early;
                early.min = hq;
                return early;
            }
            acc.add(hq);
        }
        return acc.plain(items.size());
    }
    /// With the soft minimum (as LocalContext::eval with jac_scale 0): the samples enter the soft minimum in the
    /// same order (hexes in v2h order, corners 0..7, then the centre), so the result is bit-identical.
    LocalEval eval_soft(const Point& x, double temperature, double clip) {
        if (!fixed_ready) compute_fixed();
        SoftMin soft{temperature, clip};
        HexMinima acc;
        for (Item& it : items) {
            it.P[it.at] = x;
            std::array<double, 8> c = it.corner;
            c[it.at] = corner_sample(it.P, it.at);
            for (int e : hex_topology::corner_neighbors[it.at]) c[e] = corner_sample(it.P, e);
            const double centre = centre_sample(it.P);
            double hq = 1.0;
            for (double q : c) {
                soft.add(q);
                hq = std::min(hq, q);
            }
            soft.add(centre);
            hq = std::min(hq, centre);
            acc.add(hq);
        }
        return acc.with_soft(soft, items.size());
    }
    /// eval_soft in two phases for line searches that reject most trials on the plain values: the samples, min,
    /// mean and inverted count first; only when want(plain) holds (plain: soft = min, as eval_plain) the soft
    /// minimum, from the stored samples in eval_soft's order (so bit-identical to eval_soft). `soft_done` says
    /// which one was returned. Skipping the exponentials of rejected trials saves most of a visit's cost.
    template <class Want>
    LocalEval eval_soft_if(const Point& x, double temperature, double clip, Want&& want, bool& soft_done) {
        if (!fixed_ready) compute_fixed();
        HexMinima acc;
        for (Item& it : items) {
            it.P[it.at] = x;
            std::array<double, 9>& c = it.trial;
            std::copy(it.corner.begin(), it.corner.end(), c.begin());
            c[it.at] = corner_sample(it.P, it.at);
            for (int e : hex_topology::corner_neighbors[it.at]) c[e] = corner_sample(it.P, e);
            c[8] = centre_sample(it.P);
            double hq = 1.0;
            for (double q : c) hq = std::min(hq, q);
            acc.add(hq);
        }
        const LocalEval plain = acc.plain(items.size());
        soft_done = items.empty() || want(plain);  // no hex: the default LocalEval either way
        if (!soft_done || items.empty()) return plain;
        SoftMin soft{temperature, clip};
        for (const Item& it : items)
            for (double q : it.trial) soft.add(q);
        return acc.with_soft(soft, items.size());
    }
};

/// Largest surface_deviation over all boundary vertices (the one-sided Hausdorff estimate of the mesh).
/// The same samples, each measured once: every boundary quad's centre and, per corner, the midpoint of the
/// edge leaving it (the corner's last position in the quad, as surface_deviation finds it); in one batch of
/// closest points when the projector offers closest_points (SurfaceIndex: Morton-ordered, same results).
template <class Surface, class Ctx>
inline double max_surface_deviation(const Ctx& ctx, const Surface& s, int threads) {
    const HexMesh& m = ctx.m;
    std::vector<Point> pts;
    pts.reserve(5 * m.boundary.size());
    for (const BoundaryQuad& bq : m.boundary) {
        const Quad& q = bq.nodes;
        pts.push_back(0.25 * (m.points[q[0]] + m.points[q[1]] + m.points[q[2]] + m.points[q[3]]));
        for (int i = 0; i < 4; ++i) {
            bool last = true;
            for (int k = i + 1; k < 4; ++k) last = last && q[k] != q[i];
            if (last) pts.push_back(0.5 * (m.points[q[i]] + m.points[q[(i + 1) % 4]]));
        }
    }
    std::vector<Point> on;
    surface_points(s, pts, on, threads);
    double mx = 0.0;
    for (std::size_t i = 0; i < pts.size(); ++i) mx = std::max(mx, (on[i] - pts[i]).norm());
    return mx;
}

struct LocalContext {
    HexMesh& m;
    const SmoothTopology& t;
    const CurveSlide* slide = nullptr;  ///< the curves of the on_curve vertices (curve_slide.hpp)

    /// Evaluates vertex v placed at x over its incident hexes.
    /// Samples above `clip` count as `clip` in the soft minimum (not in min / mean). With jac_scale > 0 the
    /// samples are the unnormalised Jacobians divided by the cube of each hex's mean edge length (untangling
    /// metric, nearly affine in the vertex; with per_hex_scale false: divided by jac_scale, exactly affine)
    /// instead of the scaled Jacobian ones.
    LocalEval eval(Index v, const Point& x, double temperature, double clip = 1.0, double jac_scale = 0.0,
                   bool per_hex_scale = true) const {
        SoftMin soft{temperature, clip};
        HexMinima acc;
        for (Index k = t.v2h_offset[v]; k < t.v2h_offset[v + 1]; ++k) {
            const Hex& h = m.hexes[t.v2h[k]];
            std::array<Point, 8> P;
            for (int i = 0; i < 8; ++i) P[i] = h[i] == v ? x : m.points[h[i]];
            auto sink = [&](double q) { soft.add(q); };
            double hq;
            if (jac_scale > 0 && !per_hex_scale) {
                hq = hex_min_jacobian(P, 1.0 / jac_scale, sink);
            } else if (jac_scale > 0) {
                // per-hex scale: the cube of the hex's mean edge length, so small and large hexes weigh alike
                double l = 0.0;
                for (const auto& e : hex_topology::edges) l += (P[e[0]] - P[e[1]]).norm();
                l /= 12.0;
                hq = hex_min_jacobian(P, l > 0 ? 1.0 / (l * l * l) : 1.0 / jac_scale, sink);
            } else {
                hq = hex_min_quality(P, sink);
            }
            acc.add(hq);
        }
        return acc.with_soft(soft, static_cast<std::size_t>(t.valence(v)));
    }

    /// Like eval(), without the soft minimum (no exponentials): min, mean and inverted count of the scaled
    /// Jacobians of the hexes at v with v placed at x (soft is set to min). Same min/mean/inverted as eval().
    LocalEval eval_plain(Index v, const Point& x) const {
        HexMinima acc;
        for (Index k = t.v2h_offset[v]; k < t.v2h_offset[v + 1]; ++k) {
            const Hex& h = m.hexes[t.v2h[k]];
            std::array<Point, 8> P;
            for (int i = 0; i < 8; ++i) P[i] = h[i] == v ? x : m.points[h[i]];
            const double hq = hex_min_quality(P);
            acc.add(hq);
        }
        return acc.plain(static_cast<std::size_t>(t.valence(v)));
    }

    /// Largest distance to the surface of the boundary quads at v (with v placed at x), sampled at the quad
    /// centres and at the midpoint of the edge leaving v (each edge at v is the leaving edge of one quad):
    /// a local one-sided Hausdorff estimate (the vertices themselves lie on the surface).
    template <class Surface>
    double surface_deviation(const Surface& s, Index v, const Point& x) const {
        double d = 0.0;
        for (Index k = t.v2q_offset[v]; k < t.v2q_offset[v + 1]; ++k) {
            const Quad& q = m.boundary[t.v2q[k]].nodes;
            std::array<Point, 4> P;
            int at = 0;
            for (int i = 0; i < 4; ++i) {
                P[i] = q[i] == v ? x : m.points[q[i]];
                if (q[i] == v) at = i;
            }
            const Point c = 0.25 * (P[0] + P[1] + P[2] + P[3]);
            const Point e1 = 0.5 * (P[at] + P[(at + 1) % 4]);
            d = std::max({d, (surface_point(s, c) - c).norm(), (surface_point(s, e1) - e1).norm()});
        }
        return d;
    }
    double local_min(Index v) const { return eval_plain(v, m.points[v]).min; }

    /// Mean length of the hex edges at v.
    double edge_length(Index v) const {
        double sum = 0.0;
        int cnt = 0;
        for (Index k = t.v2h_offset[v]; k < t.v2h_offset[v + 1]; ++k) {
            const Hex& h = m.hexes[t.v2h[k]];
            for (int c = 0; c < 8; ++c)
                if (h[c] == v)
                    for (int e : hex_topology::corner_neighbors[c]) {
                        sum += (m.points[h[e]] - m.points[v]).norm();
                        ++cnt;
                    }
        }
        return cnt ? sum / cnt : 0.0;
    }

    /// Area-weighted outward normal of the boundary quads at v (unit, or zero).
    Vec3 boundary_normal(Index v) const {
        Vec3 n = Vec3::Zero();
        for (Index k = t.v2q_offset[v]; k < t.v2q_offset[v + 1]; ++k) {
            const Quad& q = m.boundary[t.v2q[k]].nodes;
            n += (m.points[q[2]] - m.points[q[0]]).cross(m.points[q[3]] - m.points[q[1]]);
        }
        const double l = n.norm();
        return l > 0 ? Vec3(n / l) : Vec3::Zero();
    }

    /// Places a trial point according to the mode; false when the position is not admissible.
    template <class Surface>
    bool place(const Surface& s, VertexMode mode, const Point& x, double L, const LocalOptParams& p, Point& out, Index v) const {
        switch (mode) {
            case VertexMode::fixed: return false;
            case VertexMode::free: out = x; return true;
            case VertexMode::on_surface: {
                out = surface_point(s, x);
                return (out - x).norm() <= p.max_projection_jump * L;
            }
            case VertexMode::near_surface: {
                out = x;
                return (surface_point(s, x) - x).norm() <= p.max_offset * L;
            }
            case VertexMode::on_curve: {
                if (!slide) return false;
                out = slide->project(v, x);
                return (out - x).norm() <= p.max_projection_jump * L;
            }
        }
        return false;
    }

    /// Soft-min ascent of vertex v: numerical gradient of the soft minimum (in the tangent plane for
    /// on_surface), backtracking line search, a step is taken only if the true minimum rises (or stays and
    /// the soft minimum rises). Returns true when the vertex moved.
    template <class Surface>
    bool optimize_vertex(const Surface& s, Index v, VertexMode mode, const LocalOptParams& params) const {
        if (mode == VertexMode::fixed) return false;
        LocalOptParams p = params;
        const bool check_dev = mode == VertexMode::on_surface && p.max_deviation < std::numeric_limits<double>::infinity();
        // a trial y passes when deviation(y) <= max(bound, deviation on entry): the deviation on entry (closest-point
        // queries) is computed only when deviation(y) exceeds the bound, once (v and its neighbours do not move
        // during the visit, so it is the value on entry)
        double dev_entry = -1.0;
        auto within_deviation = [&](const Point& y) {
            const double d = surface_deviation(s, v, y);
            if (d <= p.max_deviation) return true;
            if (dev_entry < 0) dev_entry = surface_deviation(s, v, m.points[v]);
            return d <= dev_entry;
        };
        const double L = edge_length(v);
        if (!(L > 0)) return false;
        Point x = m.points[v];
        const double js = p.untangle ? L * L * L : 0.0;
        // scaled-Jacobian mode: the hexes at v gathered once (neighbours do not move during the visit), the
        // samples that do not involve v computed once; same values as eval()
        thread_local VertexStar star;
        if (!p.untangle) star.gather(m, t, v);
        auto eval_at = [&](const Point& y) {
            return p.untangle ? eval(v, y, p.temperature, p.clip, js, p.per_hex_scale) : star.eval_soft(y, p.temperature, p.clip);
        };
        LocalEval cur = eval_at(x);
        if (cur.min >= p.clip) return false;
        auto objective = [&](const LocalEval& e) { return e.soft + p.mean_weight * e.mean; };
        const double start_min = cur.min, start_obj = objective(cur);
        Vec3 n = Vec3::Zero();
        if (mode == VertexMode::on_surface) {
            n = boundary_normal(v);
            if (n.squaredNorm() == 0) n = surface_normal(s, x);
            if (n.squaredNorm() == 0) return false;
        }
        const double h = 1e-4 * L;
        double step = p.initial_step * L;
        (void)check_dev;
        bool moved = false;
        for (int it = 0; it < p.max_steps; ++it) {
            Vec3 g;  // forward differences (3 evaluations); central ones when untangling
            const double f0 = objective(cur);
            for (int d = 0; d < 3; ++d) {
                Point a = x;
                a[d] += h;
                if (p.untangle) {
                    Point b = x;
                    b[d] -= h;
                    g[d] = (objective(eval_at(a)) - objective(eval_at(b))) / (2 * h);
                } else {
                    g[d] = (objective(eval_at(a)) - f0) / h;
                }
            }
            if (mode == VertexMode::on_surface) g -= g.dot(n) * n;
            if (mode == VertexMode::on_curve) g = slide ? slide->along(v, x, g) : Vec3::Zero();
            const double gl = g.norm();
            if (!(gl > 1e-12)) break;
            const Vec3 dir = g / gl;
            bool accepted = false;
            double a = step;
            for (int ls = 0; ls < p.line_search; ++ls, a *= 0.5) {
                Point y;
                if (!place(s, mode, x + a * dir, L, p, y, v)) continue;
                // scaled-Jacobian mode: a trial whose plain values fail `better` below (more inverted hexes or a
                // lower minimum) is rejected before its soft minimum is computed (the same decisions)
                bool soft_done = true;
                const LocalEval e = p.untangle ? eval_at(y)
                                               : star.eval_soft_if(y, p.temperature, p.clip, [&](const LocalEval& pl) {
                                                     return pl.inverted <= cur.inverted && pl.min >= cur.min;
                                                 }, soft_done);
                if (!soft_done) continue;
                const bool better = p.untangle ? e.soft > cur.soft + 1e-12
                                               : e.inverted <= cur.inverted &&
                                                     (e.min > cur.min + 1e-12 || (e.min >= cur.min && objective(e) > objective(cur) + 1e-12));
                // the surface-fit bound is checked last (it costs closest-point queries); optimize_vertex raised it
                // to the vertex's current deviation when that was larger
                if (better && (!check_dev || within_deviation(y))) {
                    x = y;
                    cur = e;
                    accepted = true;
                    break;
                }
            }
            if (!accepted) break;
            moved = true;
            if (cur.min >= p.clip) break;
            step = std::min(2.0 * a, p.initial_step * L);
            if (mode == VertexMode::on_surface) {
                Vec3 nn = boundary_normal(v);
                if (nn.squaredNorm() > 0) n = nn;
            }
        }
        if (!moved) return false;
        m.points[v] = x;
        // report a move only when it mattered, so worklists drain instead of chasing round-off
        return p.untangle || cur.min > start_min + p.significant || objective(cur) > start_obj + p.significant;
    }
};

// ----------------------------------------------------------------------------------------------------------
// colour-by-colour passes

/// Sorts a vertex list (unique, ascending) into colour buckets: out_offset[c]..out_offset[c+1].
inline void bucket_by_color(const SmoothTopology& t, const std::vector<Index>& verts, std::vector<Index>& out,
                            std::vector<Index>& out_offset) {
    out_offset.assign(t.num_colors + 1, 0);
    for (Index v : verts) ++out_offset[t.color[v] + 1];
    for (int c = 0; c < t.num_colors; ++c) out_offset[c + 1] += out_offset[c];
    out.resize(verts.size());
    std::vector<Index> fill(out_offset.begin(), out_offset.end() - 1);
    for (Index v : verts) out[fill[t.color[v]]++] = v;
}

/// Runs body(v) -> bool (moved) for every listed vertex, colour by colour, in parallel inside a colour.
/// moved[v] is set to 1 for vertices whose body returned true. Returns the number moved.
template <class Body>
inline Index color_pass(const SmoothTopology& t, const std::vector<Index>& verts, int threads,
                        std::vector<std::uint8_t>& moved, Body&& body) {
    std::vector<Index> order, off;
    bucket_by_color(t, verts, order, off);
    for (int c = 0; c < t.num_colors; ++c) {
        const std::size_t lo = off[c], hi = off[c + 1];
        // vertices of one colour share no hex, so they move independently: dynamic chunks balance the
        // expensive boundary vertices (surface queries) against interior ones without changing the result
        parallel_for_dynamic(hi - lo, threads, [&](std::size_t i) {
            const Index v = order[lo + i];
            if (body(v)) moved[v] = 1;
        }, 32);
    }
    Index n = 0;
    for (Index v : verts) n += moved[v];
    return n;
}

/// Unique ascending list of the vertices of the given hexes.
inline std::vector<Index> vertices_of_hexes(const HexMesh& m, const std::vector<Index>& hexes, std::vector<std::uint8_t>& mark) {
    mark.assign(m.points.size(), 0);
    std::vector<Index> out;
    for (Index h : hexes)
        for (Index v : m.hexes[h])
            if (!mark[v]) {
                mark[v] = 1;
                out.push_back(v);
            }
    std::sort(out.begin(), out.end());
    return out;
}

/// Adds the vertices of every hex incident to a listed vertex (one ring), result unique ascending.
inline std::vector<Index> dilate(const HexMesh& m, const SmoothTopology& t, const std::vector<Index>& verts) {
    std::vector<std::uint8_t> mark(m.points.size(), 0);
    std::vector<Index> out;
    for (Index v : verts)
        for (Index k = t.v2h_offset[v]; k < t.v2h_offset[v + 1]; ++k)
            for (Index u : m.hexes[t.v2h[k]])
                if (!mark[u]) {
                    mark[u] = 1;
                    out.push_back(u);
                }
    std::sort(out.begin(), out.end());
    return out;
}

/// Movement modes of the vertices: fixed when locked (or unused), on_surface on the boundary (fixed when no
/// surface is given), free inside; a locked vertex that `slide` lists (and that has a surface) is on_curve.
inline std::vector<VertexMode> vertex_modes(const HexMesh& m, const SmoothTopology& t, const std::vector<std::uint8_t>& locked,
                                            bool have_surface, const CurveSlide* slide = nullptr) {
    std::vector<VertexMode> mode(m.points.size(), VertexMode::free);
    for (Index v = 0; v < m.num_points(); ++v) {
        if (t.valence(v) == 0) mode[v] = VertexMode::fixed;
        else if (v < static_cast<Index>(locked.size()) && locked[v])
            mode[v] = have_surface && slide && slide->slides(v) ? VertexMode::on_curve : VertexMode::fixed;
        else if (t.on_boundary[v]) mode[v] = have_surface ? VertexMode::on_surface : VertexMode::fixed;
    }
    return mode;
}

/// Boundary vertices on sharp features of the current boundary: an incident boundary quad's normal deviates
/// from the vertex normal by more than angle_deg. Vertices of hexes with quality < min_quality are never
/// marked (a badly projected quad makes a spurious turn, and such vertices must stay free to be repaired).
/// angle_deg >= 180 marks nothing.
inline std::vector<std::uint8_t> sharp_boundary_vertices(const HexMesh& m, const SmoothTopology& t, double angle_deg,
                                                          const std::vector<double>& hexq, double min_quality = 0.2) {
    std::vector<std::uint8_t> sharp(m.points.size(), 0);
    if (angle_deg >= 180.0) return sharp;
    const double cosmax = std::cos(angle_deg * 3.14159265358979323846 / 180.0);
    LocalContext ctx{const_cast<HexMesh&>(m), t};
    for (Index v = 0; v < m.num_points(); ++v) {
        if (!t.on_boundary[v]) continue;
        bool bad = false;
        for (Index k = t.v2h_offset[v]; k < t.v2h_offset[v + 1]; ++k)
            if (hexq[t.v2h[k]] < min_quality) bad = true;
        if (bad) continue;
        const Vec3 n = ctx.boundary_normal(v);
        if (n.squaredNorm() == 0) continue;
        for (Index k = t.v2q_offset[v]; k < t.v2q_offset[v + 1]; ++k) {
            const Quad& q = m.boundary[t.v2q[k]].nodes;
            Vec3 qn = (m.points[q[2]] - m.points[q[0]]).cross(m.points[q[3]] - m.points[q[1]]);
            const double l = qn.norm();
            if (l > 0 && qn.dot(n) / l < cosmax) {
                sharp[v] = 1;
                break;
            }
        }
    }
    return sharp;
}

/// Sharp boundary vertices from the surface when it offers triangle_normal(): the surface normals at the
/// projections of the vertex and of its boundary quads' centres differ by more than angle_deg. Without a
/// normal query the mesh-based sharp_boundary_vertices() is used.
template <class Surface>
inline std::vector<std::uint8_t> sharp_boundary_vertices_on(const HexMesh& m, const SmoothTopology& t, const Surface& s,
                                                            double angle_deg, const std::vector<double>& hexq, int threads) {
    if constexpr (!requires(const Point& p) { s.triangle_normal(s.closest_point(p).triangle); }) {
        return sharp_boundary_vertices(m, t, angle_deg, hexq);
    } else {
        std::vector<std::uint8_t> sharp(m.points.size(), 0);
        if (angle_deg >= 180.0) return sharp;
        const double cosmax = std::cos(angle_deg * 3.14159265358979323846 / 180.0);
        // surface normals (as surface_normal) at the quad centres, then at the boundary vertices; one batch of
        // closest points each when the projector offers closest_points
        using Hit = decltype(s.closest_point(std::declval<const Point&>()));
        auto normals_at = [&](const std::vector<Point>& pts, std::vector<Vec3>& out) {
            out.assign(pts.size(), Vec3::Zero());
            auto normal_of = [&](const Hit& cp) {
                if (cp.triangle < 0) return Vec3(Vec3::Zero());
                Vec3 n = s.triangle_normal(cp.triangle);
                const double l = n.norm();
                return l > 0 ? Vec3(n / l) : Vec3(Vec3::Zero());
            };
            if constexpr (requires(std::span<const Point> in, std::span<Hit> hits) { s.closest_points(in, hits, threads); }) {
                std::vector<Hit> cp(pts.size());
                s.closest_points(std::span<const Point>(pts), std::span<Hit>(cp), threads);
                parallel_for(pts.size(), threads, [&](std::size_t i) { out[i] = normal_of(cp[i]); }, 1024);
            } else {
                parallel_for(pts.size(), threads, [&](std::size_t i) { out[i] = surface_normal(s, pts[i]); }, 256);
            }
        };
        std::vector<Vec3> qn, vn_list;
        {
            std::vector<Point> centres(m.boundary.size());
            for (std::size_t k = 0; k < m.boundary.size(); ++k) {
                const Quad& q = m.boundary[k].nodes;
                centres[k] = Point(0.25 * (m.points[q[0]] + m.points[q[1]] + m.points[q[2]] + m.points[q[3]]));
            }
            normals_at(centres, qn);
        }
        std::vector<Index> vn_index(m.points.size(), -1);
        {
            std::vector<Point> at;
            for (Index v = 0; v < m.num_points(); ++v)
                if (t.on_boundary[v]) {
                    vn_index[v] = static_cast<Index>(at.size());
                    at.push_back(m.points[v]);
                }
            normals_at(at, vn_list);
        }
        parallel_for(m.points.size(), threads, [&](std::size_t i) {
            const Index v = static_cast<Index>(i);
            if (!t.on_boundary[v]) return;
            std::vector<Vec3> ns;
            ns.push_back(vn_list[vn_index[v]]);
            for (Index k = t.v2q_offset[v]; k < t.v2q_offset[v + 1]; ++k) ns.push_back(qn[t.v2q[k]]);
            for (std::size_t a = 0; a < ns.size() && !sharp[v]; ++a)
                for (std::size_t b = a + 1; b < ns.size(); ++b)
                    if (ns[a].squaredNorm() > 0 && ns[b].squaredNorm() > 0 && ns[a].dot(ns[b]) < cosmax) {
                        sharp[v] = 1;
                        break;
                    }
        }, 256);
        (void)hexq;
        return sharp;
    }
}

}  // namespace detail
HEXGEN_NAMESPACE_END
