// hexgen/boundary/detail/topology_restore.hpp (private)
// Topology-preserving thinning of a set of hexes towards a fixed subset, for the buffer-zone clearance's
// topology restoration (boundary/buffer_zone.hpp, rule 6).
//
// The solid a set S of hexes stands for is the interior of the union of its closed hexes (two hexes of S
// meeting only along an edge or at a corner are not connected there), its complement the union of the closed
// hexes not in S and of everything beyond the mesh's own boundary. Taking a hex h out of S keeps the solid's
// homotopy type (components, tunnels, cavities; so the Euler characteristic of its boundary) exactly when the
// part of h's boundary that the complement already holds, h ∩ B, is contractible: a non-empty, connected
// subcomplex of h's corners, edges and faces with Euler characteristic 1 (a subcomplex of a sphere other
// than the sphere itself is contractible when connected with chi 1). `simple_hex` tests that from which of
// h's 6 faces, 12 edges and 8 corners touch a hex not in S (or the mesh boundary). The mesh must be
// conforming: two hexes share a whole face, a whole edge, a corner or nothing.
//
//   thin_to_anchor(mesh, vh, nb, in, anchor, order, max_passes)
//     in: S on entry (1 = in S), the thinned set on return; anchor: hexes never taken out; order: the
//     candidates (hexes of S not in the anchor) in the order they are tried, first to go first. Passes over
//     `order` take out every hex that is simple at the moment it is visited, until a pass takes out none or
//     max_passes passes ran. Returns the number of hexes taken out. Deterministic (sequential).
// The result has the homotopy type of S on entry; the hexes left besides the anchor are where the anchor
// alone would have another topology (bridges through thin bars, patches over holes it cut).
#pragma once
#include <cstdint>
#include <span>
#include <vector>

#include "../../core/hex_mesh.hpp"
#include "../../core/hex_topology.hpp"
#include "hex_adjacency.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail {

/// Vertices on the mesh's own boundary (corners of faces with no neighbour).
inline std::vector<std::uint8_t> mesh_boundary_vertices(const HexMesh& m, const std::vector<Index>& nb) {
    std::vector<std::uint8_t> out(m.points.size(), 0);
    for (Index h = 0; h < m.num_hexes(); ++h)
        for (int f = 0; f < 6; ++f)
            if (nb[6 * h + f] == invalid_index)
                for (int k : hex_topology::faces[f]) out[m.hexes[h][k]] = 1;
    return out;
}

/// True when taking h out of the set `in` keeps the homotopy type of the solid (header comment).
inline bool simple_hex(const HexMesh& m, const VertexHexes& vh, const std::vector<Index>& nb, const std::vector<std::uint8_t>& in,
                       const std::vector<std::uint8_t>& outer, Index h) {
    const Hex& H = m.hexes[h];
    bool corner[8], edge[12];
    int chi = 0, nc = 0;
    for (int k = 0; k < 8; ++k) {
        const Index v = H[k];
        bool b = outer[v] != 0;
        for (Index g : vh.of(v)) b = b || !in[g];
        corner[k] = b;
        nc += b;
    }
    if (nc == 0) return false;  // h is interior: taking it out opens a cavity
    chi += nc;
    for (int e = 0; e < 12; ++e) {
        const int ka = hex_topology::edges[e][0], kb = hex_topology::edges[e][1];
        edge[e] = false;
        if (!corner[ka] || !corner[kb]) continue;
        const Index a = H[ka], b = H[kb];
        bool bg = false;
        for (Index g : vh.of(a))
            if (g != h && !in[g] && hex_has(m.hexes[g], b)) bg = true;
        if (!bg && outer[a] && outer[b]) {  // on the mesh boundary: a face with no neighbour holds the edge
            for (Index g : vh.of(a)) {
                if (!hex_has(m.hexes[g], b)) continue;
                for (int f = 0; f < 6 && !bg; ++f) {
                    if (nb[6 * g + f] != invalid_index) continue;
                    bool ha = false, hb = false;
                    for (int k : hex_topology::faces[f]) ha = ha || m.hexes[g][k] == a, hb = hb || m.hexes[g][k] == b;
                    bg = ha && hb;
                }
            }
        }
        edge[e] = bg;
        chi -= bg;
    }
    for (int f = 0; f < 6; ++f) {
        const Index g = nb[6 * h + f];
        chi += (g == invalid_index || !in[g]);
    }
    if (chi != 1) return false;
    // connected: the complement's corners of h joined by its edges of h
    int p[8];
    for (int k = 0; k < 8; ++k) p[k] = k;
    auto find = [&](int a) {
        while (p[a] != a) a = p[a] = p[p[a]];
        return a;
    };
    for (int e = 0; e < 12; ++e)
        if (edge[e]) {
            const int ra = find(hex_topology::edges[e][0]), rb = find(hex_topology::edges[e][1]);
            if (ra != rb) p[ra] = rb;
        }
    int roots = 0;
    for (int k = 0; k < 8; ++k) roots += corner[k] && find(k) == k;
    return roots == 1;
}

/// See the header comment.
inline Index thin_to_anchor(const HexMesh& m, const VertexHexes& vh, const std::vector<Index>& nb, std::vector<std::uint8_t>& in,
                            const std::vector<std::uint8_t>& anchor, std::span<const Index> order, int max_passes) {
    const std::vector<std::uint8_t> outer = mesh_boundary_vertices(m, nb);
    Index out = 0;
    for (int pass = 0; pass < max_passes; ++pass) {
        Index now = 0;
        for (Index h : order) {
            if (!in[h] || anchor[h]) continue;
            if (!simple_hex(m, vh, nb, in, outer, h)) continue;
            in[h] = 0;
            ++now;
        }
        out += now;
        if (now == 0) break;
    }
    return out;
}

}  // namespace detail
HEXGEN_NAMESPACE_END
