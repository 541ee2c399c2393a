// hexgen/features/feature_pillow.hpp
// Feature pillowing: a pillow layer around a chosen set of hexes (a shrink set), and the choice of that set along
// the feature chains.
//
//   std::vector<std::uint8_t> curve_turn_hexes(const HexMesh&, const FeatureReport&)
//   Index count_curve_turn_hexes(const HexMesh&, const FeatureReport&)
//   ShrinkPillowReport pillow_shrink_set(HexMesh& mesh, std::span<const std::uint8_t> in_set,
//                                         const SurfaceIndex* surface, const ShrinkPillowOptions& = {})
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
//   are copies (free to leave the curve) and strips with one chain edge each. Copies start at depth x the way from
//   v towards their sector's centre (boundary copies: towards the centre of their sector's boundary quads, then onto
//   the surface when one is given); where a hex comes out inverted the copies' offsets are halved (a few rounds),
//   the rest is left to untangle(). Faces are checked after the insertion (none shared by three hexes, boundary
//   edges in exactly two quads); a failed check puts the mesh back (report.applied false). mesh.boundary is
//   recomputed (tags of the old quads kept, the new quads get the tag of the quad of S they surround, or 0).
// Output: copy_of[v - old point count] = the vertex v copies (for new points), new hexes appended; cell_attributes
// get the value of the hex of S the new hex borders.
#pragma once
#include <algorithm>
#include <array>
#include <cstdint>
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
    double depth = 0.25;  ///< copies start this fraction of the way from v to the opposite corners (mean over their
                         ///< sector's quads on the boundary, else hexes). Default 0.25.
    int shrink_rounds = 6;  ///< rounds of halving the offsets of copies in inverted hexes. Default 6.
};

struct ShrinkPillowReport {
    bool applied = false;       ///< the layer was inserted (false: empty set or the face check failed)
    Index set_hexes = 0;        ///< hexes in the shrink set
    Index hexes_added = 0;      ///< one per face between the set and the rest
    Index vertices_added = 0;   ///< copies
    Index inverted_after = 0;   ///< inverted hexes left after the offsets were halved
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

inline ShrinkPillowReport pillow_shrink_set(HexMesh& mesh, std::span<const std::uint8_t> in_set, const SurfaceIndex* surface,
                                            const ShrinkPillowOptions& opt = {}) {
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
    // positions: each copy moves towards its sector's centre (boundary copies: along the boundary)
    auto orig = [&](Index v) { return v >= np0 ? rep.copy_of[v - np0] : v; };
    std::vector<Point> quad_sum(nc, Point::Zero()), hex_sum(nc, Point::Zero());
    std::vector<double> quad_n(nc, 0.0), hex_n(nc, 0.0);
    std::vector<std::uint8_t> copy_boundary(nc, 0);
    for (const BoundaryQuad& q : mesh.boundary) {
        for (int k = 0; k < 4; ++k) {
            const Index v = q.nodes[k];
            if (v < np0) continue;
            copy_boundary[v - np0] = 1;
            // quads of hexes of S: towards the opposite corner (its original), which opens a quad whose angle at v
            // is flat (a turn quad: v is the turn node)
            if (q.hex < nh0) quad_sum[v - np0] += saved.points[orig(q.nodes[(k + 2) % 4])], quad_n[v - np0] += 1;
        }
    }
    for (Index h = 0; h < nh0; ++h) {
        if (!in(h)) continue;
        static constexpr int opposite[8] = {6, 7, 4, 5, 2, 3, 0, 1};
        for (int c = 0; c < 8; ++c) {
            const Index v = mesh.hexes[h][c];
            if (v >= np0) hex_sum[v - np0] += saved.points[orig(mesh.hexes[h][opposite[c]])], hex_n[v - np0] += 1;
        }
    }
    std::vector<Point> dir_target(nc, Point::Zero());
    std::vector<double> wsum(nc, 0.0);
    for (Index i = 0; i < nc; ++i) {
        const bool use_quads = copy_boundary[i] && quad_n[i] > 0;
        dir_target[i] = use_quads ? quad_sum[i] : hex_sum[i];
        wsum[i] = use_quads ? quad_n[i] : hex_n[i];
    }
    std::vector<double> frac(nc, opt.depth);
    auto place = [&](Index i) {
        const Point& p = saved.points[rep.copy_of[i]];
        if (!(wsum[i] > 0)) { mesh.points[np0 + i] = p; return; }
        Point x = p + frac[i] * (dir_target[i] / wsum[i] - p);
        if (copy_boundary[i] && surface) x = surface->closest_point(x).point;
        mesh.points[np0 + i] = x;
    };
    for (Index i = 0; i < nc; ++i) place(i);
    std::vector<Index> check;
    for (Index h = 0; h < mesh.num_hexes(); ++h)
        if (h >= nh0 || in(h)) check.push_back(h);
    for (int round = 0; round < opt.shrink_rounds; ++round) {
        std::vector<std::uint8_t> shrink(nc, 0);
        bool any = false;
        for (const Index h : check)
            if (scaled_jacobian(mesh.corners(h)) <= 0)
                for (const Index v : mesh.hexes[h])
                    if (v >= np0) shrink[v - np0] = 1, any = true;
        if (!any) break;
        for (Index i = 0; i < nc; ++i)
            if (shrink[i]) frac[i] *= 0.5, place(i);
    }
    for (const Index h : check) rep.inverted_after += scaled_jacobian(mesh.corners(h)) <= 0 ? 1 : 0;
    rep.applied = true;
    rep.hexes_added = static_cast<Index>(added.size());
    rep.vertices_added = nc;
    return rep;
}

HEXGEN_NAMESPACE_END
