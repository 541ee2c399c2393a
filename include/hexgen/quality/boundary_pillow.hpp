// hexgen/quality/boundary_pillow.hpp
// Boundary pillowing: inserts one layer of hexes along the whole boundary so that no hex keeps two or more
// faces on the surface (those hexes cannot be made good by moving vertices alone).
//
//   Index count_multi_boundary_hexes(const HexMesh& mesh);                 // hexes with >= 2 boundary faces
//   PillowReport pillow_boundary(HexMesh& mesh, const PillowOptions& = {});
//
// Input: a hex mesh whose boundary is a closed 2-manifold of quads (mesh.boundary is computed when empty).
// Output, in place: every boundary vertex v keeps its index and position (it stays on the surface) and gets
// an inner copy v' = v - d n_v (n_v: area-weighted outward normal of its boundary quads, d = depth x the
// shortest hex edge at v); every existing hex uses v' instead of v; each boundary quad (a,b,c,d) gets a new
// hex (a',b',c',d', a,b,c,d) in VTK order, whose face S2 is the quad. mesh.boundary is rewritten to the new
// hexes (same nodes and tags), cell_attributes get the value of the hex the quad belonged to. Where an old
// or new hex would be inverted the offset of its boundary vertices is halved (a few rounds); whatever stays
// inverted is left to untangle(). The mesh stays conforming: every interior face is shared by two hexes.
// Precondition: no non-manifold boundary vertex (two boundary sheets touching at a vertex or an edge);
// such a vertex throws hexgen::Error, since one inner copy cannot serve both sheets.
#pragma once
#include <cstdint>
#include <vector>

#include "detail/smooth_common.hpp"

HEXGEN_NAMESPACE_BEGIN

struct PillowOptions {
    double depth = 0.4;  ///< inner copy offset, x the shortest hex edge at the vertex (the paper uses 0.5)
    int threads = 0;     ///< worker threads for the quality checks (<= 0: all hardware threads)
};

struct PillowReport {
    bool applied = false;            ///< a layer was inserted
    Index multi_face_before = 0;     ///< hexes with >= 2 boundary faces before
    Index multi_face_after = 0;      ///< ... after (0 when applied)
    Index hexes_added = 0;           ///< one per boundary quad
    Index vertices_added = 0;        ///< one per boundary vertex
    Index inverted_after = 0;        ///< inverted hexes right after insertion (untangle() handles them)
};

/// Number of hexes with two or more faces in mesh.boundary.
inline Index count_multi_boundary_hexes(const HexMesh& mesh) {
    std::vector<std::uint8_t> c(mesh.hexes.size(), 0);
    Index n = 0;
    for (const BoundaryQuad& q : mesh.boundary)
        if (q.hex >= 0 && q.hex < mesh.num_hexes() && ++c[q.hex] == 2) ++n;
    return n;
}

inline PillowReport pillow_boundary(HexMesh& mesh, const PillowOptions& opt = {}) {
    PillowReport r;
    detail::ensure_boundary(mesh);
    r.multi_face_before = count_multi_boundary_hexes(mesh);
    if (mesh.boundary.empty()) return r;
    const detail::SmoothTopology t = detail::build_topology(mesh);
    const Index n0 = mesh.num_points();
    const Index h0 = mesh.num_hexes();

    // boundary manifoldness at vertices: the quads around v must form one cycle
    {
        std::vector<std::array<Index, 2>> link;
        for (Index v = 0; v < n0; ++v) {
            if (!t.on_boundary[v]) continue;
            link.clear();
            for (Index k = t.v2q_offset[v]; k < t.v2q_offset[v + 1]; ++k) {
                const Quad& qd = mesh.boundary[t.v2q[k]].nodes;
                for (int i = 0; i < 4; ++i)
                    if (qd[i] == v) link.push_back({qd[(i + 1) % 4], qd[(i + 3) % 4]});
            }
            // follow next -> prev links from the first quad; one cycle through all of them is manifold
            std::size_t steps = 0;
            Index cur = link[0][0];
            bool ok = true;
            do {
                std::size_t found = link.size(), hits = 0;
                for (std::size_t j = 0; j < link.size(); ++j)
                    if (link[j][1] == cur) {
                        found = j;
                        ++hits;
                    }
                if (hits != 1) {
                    ok = false;
                    break;
                }
                cur = link[found][0];
                ++steps;
            } while (cur != link[0][0] && steps <= link.size());
            if (!ok || steps != link.size())
                throw Error("pillow_boundary: non-manifold boundary vertex (boundary sheets touch here)", {"", -1, -1, v});
        }
    }

    detail::LocalContext ctx{mesh, t};
    std::vector<Index> copy(n0, invalid_index);
    std::vector<Index> bverts;
    for (Index v = 0; v < n0; ++v)
        if (t.on_boundary[v]) {
            copy[v] = n0 + static_cast<Index>(bverts.size());
            bverts.push_back(v);
        }
    std::vector<Vec3> normal(bverts.size());
    std::vector<double> offset(bverts.size());
    for (std::size_t i = 0; i < bverts.size(); ++i) {
        const Index v = bverts[i];
        normal[i] = ctx.boundary_normal(v);
        double shortest = std::numeric_limits<double>::infinity();
        for (Index k = t.v2h_offset[v]; k < t.v2h_offset[v + 1]; ++k) {
            const Hex& h = mesh.hexes[t.v2h[k]];
            for (int c = 0; c < 8; ++c)
                if (h[c] == v)
                    for (int e : hex_topology::corner_neighbors[c]) shortest = std::min(shortest, (mesh.points[h[e]] - mesh.points[v]).norm());
        }
        offset[i] = opt.depth * (std::isfinite(shortest) ? shortest : 0.0);
    }
    mesh.points.resize(n0 + bverts.size());
    auto place = [&](std::size_t i) { mesh.points[n0 + i] = mesh.points[bverts[i]] - offset[i] * normal[i]; };
    for (std::size_t i = 0; i < bverts.size(); ++i) place(i);
    for (Index h = 0; h < h0; ++h)
        for (Index& v : mesh.hexes[h])
            if (copy[v] != invalid_index) v = copy[v];
    const std::vector<BoundaryQuad> old = mesh.boundary;
    mesh.hexes.reserve(h0 + old.size());
    for (auto& [name, values] : mesh.cell_attributes) values.reserve(h0 + old.size());
    for (std::size_t k = 0; k < old.size(); ++k) {
        const Quad& qd = old[k].nodes;
        mesh.hexes.push_back({copy[qd[0]], copy[qd[1]], copy[qd[2]], copy[qd[3]], qd[0], qd[1], qd[2], qd[3]});
        for (auto& [name, values] : mesh.cell_attributes) {
            const std::int32_t val = old[k].hex >= 0 && old[k].hex < static_cast<Index>(values.size()) ? values[old[k].hex] : 0;
            values.push_back(val);
        }
        mesh.boundary[k].hex = h0 + static_cast<Index>(k);
        mesh.boundary[k].face = 1;
    }
    // shrink offsets where hexes came out inverted
    std::vector<double> q;
    for (int round = 0; round < 6; ++round) {
        detail::all_hex_quality(mesh, q, opt.threads);
        std::vector<std::uint8_t> shrink(bverts.size(), 0);
        bool any = false;
        for (Index h = 0; h < mesh.num_hexes(); ++h)
            if (q[h] <= 0.0)
                for (Index v : mesh.hexes[h])
                    if (v >= n0) {
                        shrink[v - n0] = 1;
                        any = true;
                    }
        if (!any) break;
        for (std::size_t i = 0; i < bverts.size(); ++i)
            if (shrink[i]) {
                offset[i] *= 0.5;
                place(i);
            }
    }
    detail::all_hex_quality(mesh, q, opt.threads);
    for (double x : q) r.inverted_after += x <= 0.0;
    r.applied = true;
    r.hexes_added = static_cast<Index>(old.size());
    r.vertices_added = static_cast<Index>(bverts.size());
    r.multi_face_after = count_multi_boundary_hexes(mesh);
    return r;
}

HEXGEN_NAMESPACE_END
