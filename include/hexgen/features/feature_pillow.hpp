// hexgen/features/feature_pillow.hpp
// Feature pillowing: a pillow layer around a chosen set of hexes (a shrink set), and the choice of that set along
// the feature chains.
//
//   std::vector<std::uint8_t> curve_turn_hexes(const HexMesh&, const FeatureReport&)
//   Index count_curve_turn_hexes(const HexMesh&, const FeatureReport&)
//   std::vector<Point> chain_tangents(const HexMesh&, const FeatureReport&)
//   ShrinkPillowReport pillow_shrink_set(HexMesh& mesh, std::span<const std::uint8_t> in_set,
//                                         const SurfaceIndex* surface, const ShrinkPillowOptions& = {},
//                                         std::span<const Point> tangent = {})
//
// Why: a chain follows mesh edges, so where a feature curve runs across the grid the chain is a staircase, and a
// boundary quad holds two (an L: the chain turns at a node inside the curve) or three (a U) consecutive edges of
// one curve. Once the chain nodes are on the (smooth) curve, such a quad has an angle near 180 degrees at the turn
// node and its hex flattens; no node move repairs it (measured on fandisk with --features auto: 220 of the 227 hexes
// below scaled Jacobian 0.3 had such a turn). The rule "no hex with more than two edges on one curve" is
// the U case; the L case is the same defect, so both are counted and pillowed.
// curve_turn_hexes: hexes with two edges of one curve at a common chain node that is not a corner (the chain turns
//   inside the hex's face), from the chains and constraints of a FeatureReport (same vertex ids as the mesh).
// pillow_shrink_set: the classic pillow (sheet insertion) around the shrink set S: every vertex v on a face shared
//   by a hex of S and a hex outside S gets one copy per sector (hexes of S around v connected through faces at v, so
//   that S touching itself at an edge or vertex stays conforming); the hexes of S use the copies; each shared face
//   (p0..p3, outward from S) becomes a new hex (p0 p3 p2 p1 | copies): the layer between S and the rest. On the
//   boundary a quad of S gets a ring of thin quads around it, so a turn quad becomes an inner quad whose corners
//   are copies (free to leave the curve) and strips with one chain edge each. Copies are placed from the corner
//   geometry (detail::place_copies): along the bisector of v's corner in its sector, across the curve for chain
//   nodes (`tangent`, from chain_tangents), then the best of a few candidate positions per copy for the hexes
//   around it (boundary copies back onto the surface when one is given); what is left inverted is counted
//   (report.inverted_after) and left to untangle(). Faces are checked after the insertion (none shared by three hexes, boundary
//   edges in exactly two quads); a failed check puts the mesh back (report.applied false). mesh.boundary is
//   recomputed (tags of the old quads kept, the new quads get the tag of the quad of S they surround, or 0).
// Output: copy_of[v - old point count] = the vertex v copies (for new points), new hexes appended; cell_attributes
// get the value of the hex of S the new hex borders.
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <unordered_map>
#include <vector>

#include "../boundary/detail/hex_adjacency.hpp"
#include "../core/hex_mesh.hpp"
#include "../geometry/surface_index.hpp"
#include "../quality/scaled_jacobian.hpp"
#include "preserve_features.hpp"

HEXGEN_NAMESPACE_BEGIN

struct ShrinkPillowOptions {
    double depth = 0.25;  ///< copies start this fraction of the shortest sector edge at v away from v, along the
                          ///< bisector of v's corner in its sector's quads (boundary copies) or hexes. Default 0.25.
    int search_rounds = 4;  ///< rounds over all copies, each copy moved to the best of its candidate positions
                            ///< (bisector / centroid directions, along the curve or across it, 4 distances) for the
                            ///< minimum scaled Jacobian of the hexes around it (0: only the start). Default 4.
};

struct ShrinkPillowReport {
    bool applied = false;       ///< the layer was inserted (false: empty set or the face check failed)
    Index set_hexes = 0;        ///< hexes in the shrink set
    Index hexes_added = 0;      ///< one per face between the set and the rest
    Index vertices_added = 0;   ///< copies
    Index inverted_after = 0;   ///< inverted hexes (of the set and the layer) left after the placement
    std::vector<Index> copy_of; ///< per new point (index - old point count): the vertex it copies
};

namespace detail {
/// For each hex, whether the chain of one curve turns inside it (two edges of that curve at a corner of the hex
/// whose vertex is a curve node, not a corner node).
inline std::vector<std::uint8_t> curve_turns(const HexMesh& mesh, const FeatureReport& r) {
    std::vector<std::uint8_t> out(mesh.hexes.size(), 0);
    const std::size_t n = r.constraint.size();
    if (r.curve_of_vertex.size() != n) return out;
    auto on = [&](Index w, Index c) {
        return static_cast<std::size_t>(w) < n &&
               (r.curve_of_vertex[w] == c || r.constraint[w] == VertexConstraint::corner);
    };
    for (Index h = 0; h < mesh.num_hexes(); ++h) {
        const Hex& hx = mesh.hexes[h];
        for (int c = 0; c < 8 && !out[h]; ++c) {
            const Index v = hx[c];
            if (static_cast<std::size_t>(v) >= n || r.constraint[v] != VertexConstraint::curve) continue;
            const Index cv = r.curve_of_vertex[v];
            int k = 0;
            for (const int e : hex_topology::corner_neighbors[c]) k += on(hx[e], cv) ? 1 : 0;
            if (k >= 2) out[h] = 1;
        }
    }
    return out;
}
}  // namespace detail

/// Hexes in which one curve's chain turns (see the header comment): the shrink set of feature pillowing.
inline std::vector<std::uint8_t> curve_turn_hexes(const HexMesh& mesh, const FeatureReport& r) {
    return detail::curve_turns(mesh, r);
}

/// Number of hexes in which one curve's chain turns (two or more edges of one curve at a curve node).
inline Index count_curve_turn_hexes(const HexMesh& mesh, const FeatureReport& r) {
    Index n = 0;
    for (const std::uint8_t t : detail::curve_turns(mesh, r)) n += t;
    return n;
}

namespace detail {
/// Positions of the copies made by pillow_shrink_set (mesh: after the insertion; saved: before it, np0 / nh0 its
/// point / hex counts). Each copy of v starts at v + depth x (shortest edge of v in its sector) along the bisector
/// of v's corner: the sum of the unit edge vectors at v of its sector's boundary quads (boundary copies) or hexes,
/// so the copy lies inside every corner it splits, also where a quad's angle at v is flat (a chain's turn node once
/// the chain is on the curve: the bisector is then across the curve). When `tangent` gives v a curve direction,
/// the candidates include those directions with the along-curve part removed (a copy of a chain node must leave
/// the curve, or its strip quad is flat). Then search_rounds rounds: each copy takes the best of its candidates
/// (bisector, centroid of the sector's corners, each as is and across the curve; 4 distances; the current
/// position) for the minimum scaled Jacobian over the hexes that contain it. Boundary copies are put back onto
/// the surface when one is given.
inline void place_copies(HexMesh& mesh, const HexMesh& saved, Index np0, Index nh0, std::span<const std::uint8_t> in_set,
                         const std::vector<Index>& copy_of, const SurfaceIndex* surface, const ShrinkPillowOptions& opt,
                         std::span<const Point> tangent) {
    const Index nc = static_cast<Index>(copy_of.size());
    if (nc == 0) return;
    auto orig = [&](Index v) { return v >= np0 ? copy_of[v - np0] : v; };
    std::vector<Point> bis_q(nc, Point::Zero()), bis_h(nc, Point::Zero()), cen_q(nc, Point::Zero()), cen_h(nc, Point::Zero());
    std::vector<double> nq(nc, 0.0), nhx(nc, 0.0), len(nc, std::numeric_limits<double>::infinity());
    std::vector<std::uint8_t> is_boundary(nc, 0);
    auto unit = [](const Point& d) { const double n = d.norm(); return n > 0 ? Point(d / n) : Point(Point::Zero()); };
    for (const BoundaryQuad& q : mesh.boundary) {
        for (int k = 0; k < 4; ++k) {
            const Index v = q.nodes[k];
            if (v < np0) continue;
            const Index i = v - np0;
            is_boundary[i] = 1;
            if (q.hex >= nh0 || !in_set[q.hex]) continue;  // a quad of the sector: one of S's hexes
            const Point& p = saved.points[orig(v)];
            const Point a = saved.points[orig(q.nodes[(k + 1) % 4])] - p, b = saved.points[orig(q.nodes[(k + 3) % 4])] - p;
            bis_q[i] += unit(a) + unit(b);
            Point c = Point::Zero();
            for (const Index w : q.nodes) c += saved.points[orig(w)];
            cen_q[i] += c / 4 - p;
            nq[i] += 1;
            len[i] = std::min({len[i], a.norm(), b.norm()});
        }
    }
    for (Index h = 0; h < nh0; ++h) {
        if (!in_set[h]) continue;
        const Hex& hx = mesh.hexes[h];
        Point c = Point::Zero();
        for (const Index w : hx) c += saved.points[orig(w)];
        c /= 8;
        for (int k = 0; k < 8; ++k) {
            const Index v = hx[k];
            if (v < np0) continue;
            const Index i = v - np0;
            const Point& p = saved.points[orig(v)];
            for (const int e : hex_topology::corner_neighbors[k]) {
                const Point d = saved.points[orig(hx[e])] - p;
                bis_h[i] += unit(d);
                if (!is_boundary[i]) len[i] = std::min(len[i], d.norm());
            }
            cen_h[i] += c - p;
            nhx[i] += 1;
        }
    }
    // candidate directions per copy (unit vectors), the first is the start
    std::vector<std::array<Point, 6>> dirs(nc);
    std::vector<int> ndirs(nc, 0);
    for (Index i = 0; i < nc; ++i) {
        const bool bq = is_boundary[i] && nq[i] > 0;
        Point t = Point::Zero();
        const Index v = copy_of[i];
        if (static_cast<std::size_t>(v) < tangent.size()) t = unit(tangent[v]);
        auto add = [&](const Point& d0) {
            const Point d = unit(d0);
            if (d.squaredNorm() > 0.25 && ndirs[i] < 6) dirs[i][ndirs[i]++] = d;
        };
        auto add_both = [&](const Point& d0) {  // across the curve first (a chain node's copy must leave it)
            const Point d = unit(d0);
            if (d.squaredNorm() == 0) return;
            if (t.squaredNorm() > 0) add(d - d.dot(t) * t);
            add(d);
        };
        if (bq) add_both(bis_q[i]), add_both(cen_q[i]);
        add_both(bis_h[i]);
        add_both(cen_h[i]);
        if (!std::isfinite(len[i])) len[i] = 0;
    }
    const VertexHexes vh = vertex_hexes(mesh);
    auto put = [&](Index i, const Point& x) {
        mesh.points[np0 + i] = (is_boundary[i] && surface) ? surface->closest_point(x).point : x;
    };
    // score of a copy's position: the sum over its hexes of min(SJ, 0.3), so that each hex below 0.3 counts
    // (a max-min score stalls where another copy holds the worst hex)
    auto score = [&](Index i) {
        double sum = 0;
        for (const Index h : vh.of(np0 + i)) sum += std::min(scaled_jacobian(mesh.corners(h)), 0.3);
        return sum;
    };
    for (Index i = 0; i < nc; ++i) {
        const Point& p = saved.points[copy_of[i]];
        put(i, ndirs[i] > 0 ? Point(p + opt.depth * len[i] * dirs[i][0]) : p);
    }
    static constexpr double steps[5] = {0.05, 0.1, 0.2, 0.3, 0.45};
    for (int round = 0; round < opt.search_rounds; ++round) {
        bool moved = false;
        for (Index i = 0; i < nc; ++i) {
            const Point& p = saved.points[copy_of[i]];
            Point best = mesh.points[np0 + i];
            double best_s = score(i);
            for (int d = 0; d < ndirs[i]; ++d)
                for (const double t : steps) {
                    put(i, p + t * len[i] * dirs[i][d]);
                    const double sc = score(i);
                    if (sc > best_s + 1e-12) best_s = sc, best = mesh.points[np0 + i], moved = true;
                }
            mesh.points[np0 + i] = best;
        }
        if (!moved) break;
    }
}
}  // namespace detail

/// Per mesh vertex, the direction of its chain at it (next node - previous node; one-sided at a chain's ends),
/// zero for vertices on no chain and for corner nodes: the `tangent` argument of pillow_shrink_set.
inline std::vector<Point> chain_tangents(const HexMesh& mesh, const FeatureReport& r) {
    std::vector<Point> t(mesh.points.size(), Point::Zero());
    for (const CurveChain& c : r.chains) {
        if (!c.preserved || c.nodes.size() < 2) continue;
        const std::size_t n = c.nodes.size();
        for (std::size_t k = 0; k < n; ++k) {
            const Index v = c.nodes[k];
            if (static_cast<std::size_t>(v) >= t.size()) continue;
            if (static_cast<std::size_t>(v) < r.constraint.size() && r.constraint[v] == VertexConstraint::corner) continue;
            const Index a = c.nodes[k > 0 ? k - 1 : k], b = c.nodes[k + 1 < n ? k + 1 : k];
            t[v] = mesh.points[b] - mesh.points[a];
        }
    }
    return t;
}

inline ShrinkPillowReport pillow_shrink_set(HexMesh& mesh, std::span<const std::uint8_t> in_set, const SurfaceIndex* surface,
                                            const ShrinkPillowOptions& opt = {}, std::span<const Point> tangent = {}) {
    ShrinkPillowReport rep;
    const Index nh0 = mesh.num_hexes(), np0 = mesh.num_points();
    if (in_set.size() != static_cast<std::size_t>(nh0)) throw Error("pillow_shrink_set: set size differs from the hex count");
    for (Index h = 0; h < nh0; ++h) rep.set_hexes += in_set[h] ? 1 : 0;
    if (rep.set_hexes == 0) return rep;
    if (mesh.boundary.empty()) compute_boundary(mesh);
    const HexMesh saved = mesh;
    const detail::VertexHexes vh = detail::vertex_hexes(mesh);
    auto in = [&](Index h) { return h != invalid_index && in_set[h] != 0; };
    auto neighbour = [&](Index h, int f) {
        const Quad q = mesh.face(h, f);
        for (const Index g : vh.of(q[0]))
            if (g != h && detail::hex_has(mesh.hexes[g], q[1]) && detail::hex_has(mesh.hexes[g], q[2]) &&
                detail::hex_has(mesh.hexes[g], q[3]))
                return g;
        return invalid_index;
    };
    // faces between the set and the rest (seen from the hex of S), and the vertices on them
    struct Iface { Index hex; int face; };
    std::vector<Iface> ifaces;
    std::vector<std::uint8_t> on_iface(np0, 0);
    for (Index h = 0; h < nh0; ++h) {
        if (!in(h)) continue;
        for (int f = 0; f < 6; ++f) {
            const Index g = neighbour(h, f);
            if (g == invalid_index || in(g)) continue;
            ifaces.push_back({h, f});
            for (const Index v : mesh.face(h, f)) on_iface[v] = 1;
        }
    }
    if (ifaces.empty()) return rep;
    // boundary quads per vertex (for the boundary copies' directions) and per hex (tags)
    std::vector<std::uint8_t> on_boundary(np0, 0);
    for (const BoundaryQuad& q : mesh.boundary)
        for (const Index v : q.nodes) on_boundary[v] = 1;
    // sectors: hexes of S around v joined through faces containing v; one copy per sector
    // copy_slot: for (hex of S, corner) the copy index, filled per vertex
    std::vector<Index> corner_copy(static_cast<std::size_t>(nh0) * 8, invalid_index);
    std::vector<Index> sector_hexes;
    detail::SmallUnionFind uf;
    for (Index v = 0; v < np0; ++v) {
        if (!on_iface[v]) continue;
        sector_hexes.clear();
        for (const Index h : vh.of(v))
            if (in(h)) sector_hexes.push_back(h);
        const int m = static_cast<int>(sector_hexes.size());
        uf.reset(m);
        for (int i = 0; i < m; ++i)
            for (int j = i + 1; j < m; ++j) {
                int common = 0;
                for (const Index a : mesh.hexes[sector_hexes[i]]) common += detail::hex_has(mesh.hexes[sector_hexes[j]], a) ? 1 : 0;
                if (common >= 4) uf.unite(i, j);  // share a face (through v)
            }
        std::vector<Index> root_copy(m, invalid_index);
        for (int i = 0; i < m; ++i) {
            const int r0 = uf.find(i);
            if (root_copy[r0] == invalid_index) {
                root_copy[r0] = mesh.num_points();
                mesh.points.push_back(mesh.points[v]);
                rep.copy_of.push_back(v);
            }
            const Hex& hx = mesh.hexes[sector_hexes[i]];
            for (int c = 0; c < 8; ++c)
                if (hx[c] == v) corner_copy[static_cast<std::size_t>(sector_hexes[i]) * 8 + c] = root_copy[r0];
        }
    }
    const Index nc = static_cast<Index>(rep.copy_of.size());
    // new hexes: for each shared face (outward from S: p0..p3) the hex (p0 p3 p2 p1 | their copies), whose bottom
    // normal points into S, towards the copies
    auto copy_in = [&](Index h, Index v) {
        const Hex& hx = mesh.hexes[h];
        for (int c = 0; c < 8; ++c)
            if (hx[c] == v) return corner_copy[static_cast<std::size_t>(h) * 8 + c];
        return invalid_index;
    };
    std::vector<Hex> added;
    std::vector<Index> added_from;
    added.reserve(ifaces.size());
    for (const Iface& fc : ifaces) {
        const Quad q = mesh.face(fc.hex, fc.face);
        const Quad b{q[0], q[3], q[2], q[1]};
        Hex nhx{};
        for (int k = 0; k < 4; ++k) nhx[k] = b[k], nhx[k + 4] = copy_in(fc.hex, b[k]);
        added.push_back(nhx);
        added_from.push_back(fc.hex);
    }
    // the hexes of S use the copies
    for (Index h = 0; h < nh0; ++h) {
        if (!in(h)) continue;
        for (int c = 0; c < 8; ++c) {
            const Index cp = corner_copy[static_cast<std::size_t>(h) * 8 + c];
            if (cp != invalid_index) mesh.hexes[h][c] = cp;
        }
    }
    for (std::size_t k = 0; k < added.size(); ++k) {
        mesh.hexes.push_back(added[k]);
        for (auto& [name, values] : mesh.cell_attributes)
            if (values.size() == static_cast<std::size_t>(nh0 + static_cast<Index>(k))) values.push_back(values[added_from[k]]);
    }
    // boundary again, tags kept for quads that still exist; a new quad takes the tag of a quad of S at its vertex
    {
        std::unordered_map<detail::QuadKey, std::int32_t, detail::QuadKeyHash> tag_of;
        std::vector<std::int32_t> set_tag(nh0, 0);
        for (const BoundaryQuad& q : saved.boundary) {
            if (q.tag != 0) tag_of.emplace(detail::QuadKey(q.nodes), q.tag);
            if (q.hex >= 0 && q.hex < nh0) set_tag[q.hex] = q.tag;
        }
        compute_boundary(mesh);
        for (BoundaryQuad& q : mesh.boundary) {
            Quad key = q.nodes;
            // the same quad before, with copies mapped back
            for (Index& v : key)
                if (v >= np0) v = rep.copy_of[v - np0];
            const auto it = tag_of.find(detail::QuadKey(key));
            if (it != tag_of.end()) q.tag = it->second;
            else if (q.hex >= nh0) q.tag = set_tag[added_from[q.hex - nh0]];
        }
    }
    // face check: no face in three hexes, every boundary edge in exactly two boundary quads
    bool ok = true;
    {
        const detail::VertexHexes vh2 = detail::vertex_hexes(mesh);
        auto count_face = [&](const Quad& q) {
            int n = 0;
            for (const Index g : vh2.of(q[0]))
                if (detail::hex_has(mesh.hexes[g], q[1]) && detail::hex_has(mesh.hexes[g], q[2]) && detail::hex_has(mesh.hexes[g], q[3])) ++n;
            return n;
        };
        for (Index h = 0; h < mesh.num_hexes() && ok; ++h) {
            if (h < nh0 && !in(h)) continue;
            for (int f = 0; f < 6 && ok; ++f) ok = count_face(mesh.face(h, f)) <= 2;
        }
        std::vector<std::array<Index, 2>> be;
        for (const BoundaryQuad& q : mesh.boundary)
            for (int k = 0; k < 4; ++k) be.push_back({std::min(q.nodes[k], q.nodes[(k + 1) % 4]), std::max(q.nodes[k], q.nodes[(k + 1) % 4])});
        std::sort(be.begin(), be.end());
        for (std::size_t i = 0; i < be.size() && ok;) {
            std::size_t j = i;
            while (j < be.size() && be[j] == be[i]) ++j;
            ok = j - i == 2;
            i = j;
        }
    }
    if (!ok) {
        mesh = saved;
        rep.copy_of.clear();
        return rep;
    }
    // positions (see place_copies): from the corner geometry of the copy's sector, then the best of a few
    // candidates per copy for the hexes around it
    std::vector<Index> check;
    for (Index h = 0; h < mesh.num_hexes(); ++h)
        if (h >= nh0 || in(h)) check.push_back(h);
    detail::place_copies(mesh, saved, np0, nh0, in_set, rep.copy_of, surface, opt, tangent);
    for (const Index h : check) rep.inverted_after += scaled_jacobian(mesh.corners(h)) <= 0 ? 1 : 0;
    rep.applied = true;
    rep.hexes_added = static_cast<Index>(added.size());
    rep.vertices_added = nc;
    return rep;
}

HEXGEN_NAMESPACE_END
