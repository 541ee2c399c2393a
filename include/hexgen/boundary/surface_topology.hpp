// hexgen/boundary/surface_topology.hpp
// Topology of a polygon surface given by vertex indices (the boundary quads of a HexMesh, or the triangles
// of a SurfaceMesh): connected components (through shared edges), Euler characteristic V - E + F of each,
// and whether it is a closed 2-manifold (every edge used by exactly two faces, every vertex a single fan).
//
// Input:  faces as std::array<Index, N> (N = 3 or 4) over vertex ids < num_points.
// Output: SurfaceTopology { components, euler (per component, sorted descending), closed, manifold,
//         boundary_edges, non_manifold_edges, non_manifold_vertices }.
// Components are counted through shared edges; unreferenced vertices are ignored.
#pragma once
#include <algorithm>
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "../core/hex_mesh.hpp"
#include "../core/surface_mesh.hpp"

HEXGEN_NAMESPACE_BEGIN

struct SurfaceTopology {
    Index components = 0;
    std::vector<std::int64_t> euler;  ///< per component, sorted descending
    bool closed = false;              ///< no boundary edge and no edge with more than two faces
    bool manifold = false;            ///< closed and every vertex is a single fan
    Index boundary_edges = 0;         ///< edges with one face
    Index non_manifold_edges = 0;     ///< edges with three or more faces
    Index non_manifold_vertices = 0;  ///< vertices whose faces form more than one fan
    std::int64_t euler_total() const {
        std::int64_t s = 0;
        for (auto e : euler) s += e;
        return s;
    }
};

namespace detail {
struct TopoUF {
    std::vector<Index> p;
    explicit TopoUF(std::size_t n) : p(n) {
        for (std::size_t i = 0; i < n; ++i) p[i] = static_cast<Index>(i);
    }
    Index find(Index a) {
        while (p[a] != a) a = p[a] = p[p[a]];
        return a;
    }
    void unite(Index a, Index b) {
        a = find(a);
        b = find(b);
        if (a != b) p[std::max(a, b)] = std::min(a, b);
    }
};
}  // namespace detail

template <std::size_t N>
SurfaceTopology surface_topology(Index num_points, std::span<const std::array<Index, N>> faces) {
    SurfaceTopology t;
    const std::size_t nf = faces.size();
    struct E {
        std::uint64_t key;
        Index face;
    };
    std::vector<E> edges;
    edges.reserve(nf * N);
    for (std::size_t f = 0; f < nf; ++f)
        for (std::size_t k = 0; k < N; ++k) {
            const auto a = static_cast<std::uint32_t>(faces[f][k]), b = static_cast<std::uint32_t>(faces[f][(k + 1) % N]);
            edges.push_back({(std::uint64_t(std::min(a, b)) << 32) | std::max(a, b), static_cast<Index>(f)});
        }
    std::sort(edges.begin(), edges.end(), [](const E& x, const E& y) { return x.key != y.key ? x.key < y.key : x.face < y.face; });
    detail::TopoUF uf(nf);
    std::vector<std::int64_t> comp_e;
    std::size_t nedges = 0;
    std::vector<Index> edge_face0;  // first face of every edge, to attribute it to a component
    const std::size_t ne = edges.size();
    for (std::size_t i = 0; i < ne;) {
        const std::uint64_t key = edges[i].key;
        std::size_t j = i + 1;
        while (j < ne && edges[j].key == key) ++j;
        const std::size_t c = j - i;
        if (c == 1) ++t.boundary_edges;
        if (c > 2) ++t.non_manifold_edges;
        for (std::size_t k = i + 1; k < j; ++k) uf.unite(edges[i].face, edges[k].face);
        edge_face0.push_back(edges[i].face);
        ++nedges;
        i = j;
    }
    // vertices: fans
    std::vector<std::pair<Index, Index>> vf;
    vf.reserve(nf * N);
    for (std::size_t f = 0; f < nf; ++f)
        for (std::size_t k = 0; k < N; ++k) vf.emplace_back(faces[f][k], static_cast<Index>(f));
    std::sort(vf.begin(), vf.end());
    std::vector<std::pair<Index, Index>> vertex_face0;  // (vertex, a face) per referenced vertex
    std::vector<int> lp;
    std::vector<std::array<Index, 2>> w;
    for (std::size_t i = 0; i < vf.size();) {
        std::size_t j = i;
        const Index v = vf[i].first;
        while (j < vf.size() && vf[j].first == v) ++j;
        const int n = static_cast<int>(j - i);
        vertex_face0.emplace_back(v, vf[i].second);
        lp.resize(n);
        w.resize(n);
        for (int a = 0; a < n; ++a) {
            lp[a] = a;
            const auto& F = faces[vf[i + a].second];
            const std::size_t k = static_cast<std::size_t>(std::find(F.begin(), F.end(), v) - F.begin());
            w[a] = {F[(k + 1) % N], F[(k + N - 1) % N]};
        }
        auto find = [&](int a) {
            while (lp[a] != a) a = lp[a] = lp[lp[a]];
            return a;
        };
        for (int a = 0; a < n; ++a)
            for (int b = a + 1; b < n; ++b)
                if (w[a][0] == w[b][0] || w[a][0] == w[b][1] || w[a][1] == w[b][0] || w[a][1] == w[b][1]) {
                    const int ra = find(a), rb = find(b);
                    if (ra != rb) lp[std::max(ra, rb)] = std::min(ra, rb);
                }
        int fans = 0;
        for (int a = 0; a < n; ++a) fans += find(a) == a;
        if (fans > 1) ++t.non_manifold_vertices;
        i = j;
    }
    (void)num_points;
    // components and Euler characteristics
    std::vector<Index> root_id(nf, invalid_index);
    Index nc = 0;
    for (std::size_t f = 0; f < nf; ++f) {
        const Index r = uf.find(static_cast<Index>(f));
        if (root_id[r] == invalid_index) root_id[r] = nc++;
    }
    std::vector<std::int64_t> chi(nc, 0);
    for (std::size_t f = 0; f < nf; ++f) chi[root_id[uf.find(static_cast<Index>(f))]] += 1;
    for (Index f0 : edge_face0) chi[root_id[uf.find(f0)]] -= 1;
    for (const auto& [v, f0] : vertex_face0) chi[root_id[uf.find(f0)]] += 1;
    (void)nedges;
    std::sort(chi.begin(), chi.end(), std::greater<>());
    t.components = nc;
    t.euler = std::move(chi);
    t.closed = t.boundary_edges == 0 && t.non_manifold_edges == 0;
    t.manifold = t.closed && t.non_manifold_vertices == 0;
    return t;
}

/// Topology of the boundary quads of a hex mesh (mesh.boundary; compute_boundary first).
inline SurfaceTopology boundary_topology(const HexMesh& mesh) {
    std::vector<Quad> q;
    q.reserve(mesh.boundary.size());
    for (const auto& b : mesh.boundary) q.push_back(b.nodes);
    return surface_topology<4>(mesh.num_points(), std::span<const Quad>(q));
}

/// Topology of a triangle surface (by vertex index: weld duplicated positions first if needed).
inline SurfaceTopology surface_topology(const SurfaceMesh& s) {
    return surface_topology<3>(s.num_points(), std::span<const Tri>(s.triangles));
}

HEXGEN_NAMESPACE_END
