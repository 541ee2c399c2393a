// hexgen/features/feature_set.hpp
// FeatureSet: the sharp features of a triangle surface, and build_feature_set() which makes one from a list
// of feature edges.
//
//   FeatureSet build_feature_set(const SurfaceMesh&, std::span<const std::array<Index,2>> edges,
//                                std::span<const Index> extra_corners, const FeatureOptions& = {})
// Input: surface, feature edges (pairs of surface vertex ids, any order, duplicates ignored), corners the caller
// insists on. Output: the edges chained into curves (polylines of surface vertex ids) that stop at corners;
// corners = vertices where 1 or >= 3 feature edges meet, the caller's corners, and (when turn_angle_degrees < 180)
// vertices where a curve turns by more than turn_angle_degrees; curves without any corner are closed loops.
// Patches: triangles connected across non-feature edges share a patch id (triangle -> patch, 0-based).
// Deterministic: curves are traced from corners in increasing vertex order, then loops from their lowest vertex.
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include "../core/error.hpp"
#include "../core/surface_mesh.hpp"
#include "../core/types.hpp"

HEXGEN_NAMESPACE_BEGIN

/// Options of feature detection and of building a feature set from edges.
struct FeatureOptions {
    double angle_degrees = 30.0;       ///< an edge is sharp when its two faces' normals differ by more than this
                                       ///< (0 = flat). Default 30.
    bool boundary_edges = true;        ///< edges of an open surface (one face) are features. Default on.
    bool non_manifold_edges = true;    ///< edges with three or more faces are features. Default on.
    double turn_angle_degrees = 60.0;  ///< a curve vertex where the curve direction turns by more than this is a
                                       ///< corner (>= 180: off). Default 60.
};

/// One feature curve: a polyline of surface vertices from corner to corner, or a closed loop.
struct FeatureCurve {
    std::vector<Index> vertices;  ///< surface vertex ids in order; for a closed curve the first is not repeated
    bool closed = false;          ///< a loop without corners
    std::vector<Point> points;    ///< positions of the vertices (closed: the first point repeated at the end)
    /// Arc length of the polyline.
    double length() const {
        double l = 0;
        for (std::size_t i = 1; i < points.size(); ++i) l += (points[i] - points[i - 1]).norm();
        return l;
    }
};

/// Sharp features of a surface.
struct FeatureSet {
    std::vector<FeatureCurve> curves;
    std::vector<Index> corners;          ///< surface vertex ids, sorted
    std::vector<Index> triangle_patch;   ///< per surface triangle, its patch id
    Index num_patches = 0;
    /// All feature edges (min, max), sorted.
    std::vector<std::array<Index, 2>> edges() const {
        std::vector<std::array<Index, 2>> e;
        for (const FeatureCurve& c : curves) {
            const std::size_t n = c.vertices.size();
            for (std::size_t i = 0; i + 1 < n + (c.closed ? 1 : 0); ++i) {
                Index a = c.vertices[i], b = c.vertices[(i + 1) % n];
                e.push_back({std::min(a, b), std::max(a, b)});
            }
        }
        std::sort(e.begin(), e.end());
        return e;
    }
};

/// Chains and corner nodes found on a hex mesh by an earlier preserve_features (features/preserve_features.hpp) on
/// the same mesh, possibly with vertices added since (feature pillowing): given back to preserve_features, they are
/// kept instead of searched again, so that the pipeline's two feature stages use the same chains.
struct FeatureChains {
    std::vector<Index> corner_nodes;         ///< per FeatureSet corner, its mesh vertex (invalid_index: none)
    std::vector<std::vector<Index>> chains;  ///< per FeatureSet curve, its mesh vertices in order (empty: none)
    bool empty() const { return corner_nodes.empty() && chains.empty(); }
};

namespace detail {
/// Unique undirected surface edges with the triangles using them (CSR over sorted edges).
struct SurfaceEdges {
    std::vector<std::array<Index, 2>> edge;   ///< (min, max), sorted
    std::vector<Index> first;                 ///< edge e uses tris[first[e] .. first[e+1])
    std::vector<Index> tris;
    Index find(Index a, Index b) const {
        const std::array<Index, 2> k{std::min(a, b), std::max(a, b)};
        auto it = std::lower_bound(edge.begin(), edge.end(), k);
        return (it != edge.end() && *it == k) ? static_cast<Index>(it - edge.begin()) : invalid_index;
    }
};
inline SurfaceEdges surface_edges(const SurfaceMesh& s) {
    struct R { Index a, b, t; };
    std::vector<R> r;
    r.reserve(s.triangles.size() * 3);
    for (Index t = 0; t < s.num_triangles(); ++t)
        for (int k = 0; k < 3; ++k) {
            Index a = s.triangles[t][k], b = s.triangles[t][(k + 1) % 3];
            if (a == b) continue;
            r.push_back({std::min(a, b), std::max(a, b), t});
        }
    std::sort(r.begin(), r.end(), [](const R& x, const R& y) {
        return x.a != y.a ? x.a < y.a : x.b != y.b ? x.b < y.b : x.t < y.t;
    });
    SurfaceEdges e;
    for (std::size_t i = 0; i < r.size(); ++i) {
        if (i == 0 || r[i].a != r[i - 1].a || r[i].b != r[i - 1].b) {
            e.edge.push_back({r[i].a, r[i].b});
            e.first.push_back(static_cast<Index>(e.tris.size()));
        }
        e.tris.push_back(r[i].t);
    }
    e.first.push_back(static_cast<Index>(e.tris.size()));
    return e;
}
}  // namespace detail

/// Chains feature edges into curves, finds corners and splits the surface into patches (see the header comment).
inline FeatureSet build_feature_set(const SurfaceMesh& s, std::span<const std::array<Index, 2>> in_edges,
                                    std::span<const Index> extra_corners, const FeatureOptions& opt = {}) {
    const Index n = s.num_points();
    std::vector<std::array<Index, 2>> edges;
    edges.reserve(in_edges.size());
    for (std::size_t i = 0; i < in_edges.size(); ++i) {
        const auto& e = in_edges[i];
        if (e[0] < 0 || e[1] < 0 || e[0] >= n || e[1] >= n)
            throw Error("feature edge vertex index out of range", ErrorLocation{{}, -1, -1, static_cast<std::int64_t>(i)});
        if (e[0] == e[1]) continue;
        edges.push_back({std::min(e[0], e[1]), std::max(e[0], e[1])});
    }
    std::sort(edges.begin(), edges.end());
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
    // vertex -> incident feature edges (CSR)
    std::vector<Index> first(n + 1, 0), inc(edges.size() * 2);
    for (const auto& e : edges) ++first[e[0] + 1], ++first[e[1] + 1];
    for (Index v = 0; v < n; ++v) first[v + 1] += first[v];
    {
        std::vector<Index> fill(first.begin(), first.end() - 1);
        for (Index i = 0; i < static_cast<Index>(edges.size()); ++i) inc[fill[edges[i][0]]++] = i, inc[fill[edges[i][1]]++] = i;
    }
    auto other = [&](Index e, Index v) { return edges[e][0] == v ? edges[e][1] : edges[e][0]; };
    std::vector<std::uint8_t> corner(n, 0);
    for (const Index c : extra_corners) {
        if (c < 0 || c >= n) throw Error("feature corner index out of range", ErrorLocation{{}, -1, -1, c});
        corner[c] = 1;
    }
    const double cos_turn = std::cos(opt.turn_angle_degrees * 3.14159265358979323846 / 180.0);
    for (Index v = 0; v < n; ++v) {
        const Index val = first[v + 1] - first[v];
        if (val == 0) continue;
        if (val != 2) { corner[v] = 1; continue; }
        if (opt.turn_angle_degrees >= 180.0) continue;
        const Vec3 d0 = s.points[v] - s.points[other(inc[first[v]], v)];
        const Vec3 d1 = s.points[other(inc[first[v] + 1], v)] - s.points[v];
        const double l = d0.norm() * d1.norm();
        if (l > 0 && d0.dot(d1) / l < cos_turn) corner[v] = 1;
    }
    FeatureSet fs;
    for (Index v = 0; v < n; ++v)
        if (corner[v] && first[v + 1] > first[v]) fs.corners.push_back(v);
    for (const Index c : extra_corners)
        if (first[c + 1] == first[c]) fs.corners.push_back(c);  // isolated corner the caller asked for
    std::sort(fs.corners.begin(), fs.corners.end());
    fs.corners.erase(std::unique(fs.corners.begin(), fs.corners.end()), fs.corners.end());

    std::vector<std::uint8_t> used(edges.size(), 0);
    auto trace = [&](Index start, Index e0) {
        FeatureCurve c;
        c.vertices.push_back(start);
        Index v = start, e = e0;
        for (;;) {
            used[e] = 1;
            v = other(e, v);
            if (v == start) { c.closed = true; break; }
            c.vertices.push_back(v);
            if (corner[v]) break;
            Index next = invalid_index;
            for (Index k = first[v]; k < first[v + 1]; ++k)
                if (!used[inc[k]]) { next = inc[k]; break; }
            if (next == invalid_index) break;
            e = next;
        }
        for (Index id : c.vertices) c.points.push_back(s.points[id]);
        if (c.closed) {
            c.points.push_back(s.points[start]);
            // a loop through a corner is an open curve from that corner back to itself
            if (corner[start]) { c.closed = false; c.vertices.push_back(start); }
        }
        fs.curves.push_back(std::move(c));
    };
    for (Index v = 0; v < n; ++v)
        if (corner[v])
            for (Index k = first[v]; k < first[v + 1]; ++k)
                if (!used[inc[k]]) trace(v, inc[k]);
    for (Index i = 0; i < static_cast<Index>(edges.size()); ++i)
        if (!used[i]) trace(edges[i][0], i);

    // patches: flood fill across non-feature edges
    const detail::SurfaceEdges se = detail::surface_edges(s);
    std::vector<std::uint8_t> is_feature(se.edge.size(), 0);
    for (std::size_t i = 0; i < se.edge.size(); ++i)
        is_feature[i] = std::binary_search(edges.begin(), edges.end(), se.edge[i]) ? 1 : 0;
    // triangle -> its 3 edges
    std::vector<std::array<Index, 3>> tri_edges(s.triangles.size());
    for (Index t = 0; t < s.num_triangles(); ++t)
        for (int k = 0; k < 3; ++k) tri_edges[t][k] = se.find(s.triangles[t][k], s.triangles[t][(k + 1) % 3]);
    fs.triangle_patch.assign(s.triangles.size(), invalid_index);
    std::vector<Index> stack;
    for (Index t0 = 0; t0 < s.num_triangles(); ++t0) {
        if (fs.triangle_patch[t0] != invalid_index) continue;
        const Index p = fs.num_patches++;
        fs.triangle_patch[t0] = p;
        stack.assign(1, t0);
        while (!stack.empty()) {
            const Index t = stack.back();
            stack.pop_back();
            for (const Index e : tri_edges[t]) {
                if (e == invalid_index || is_feature[e]) continue;
                for (Index k = se.first[e]; k < se.first[e + 1]; ++k) {
                    const Index u = se.tris[k];
                    if (fs.triangle_patch[u] == invalid_index) fs.triangle_patch[u] = p, stack.push_back(u);
                }
            }
        }
    }
    return fs;
}

HEXGEN_NAMESPACE_END
