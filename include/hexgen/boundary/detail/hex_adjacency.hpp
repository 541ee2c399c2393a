// hexgen/boundary/detail/hex_adjacency.hpp (private)
// Adjacency of a conforming HexMesh used by the boundary stages:
//   VertexHexes      CSR list of the hexes around each vertex (offset[v] .. offset[v+1] in hexes)
//   face_neighbors   for hex h and local face f, the other hex sharing that face (or invalid_index)
//   surface-distance helpers that work with any "surface" type offering signed_distance(p) and
//   closest_point(p).point (SurfaceIndex, or an analytic stand-in in tests); a batch
//   signed_distances(span<const Point>, span<double>, threads) is used when present.
#pragma once
#include <algorithm>
#include <cstdint>
#include <span>
#include <vector>

#include "../../core/hex_mesh.hpp"
#include "../../core/parallel.hpp"
#include "../../quality/scaled_jacobian.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail {

struct VertexHexes {
    std::vector<Index> offset;  ///< num_points + 1 entries
    std::vector<Index> hexes;   ///< hex ids, ascending per vertex
    std::span<const Index> of(Index v) const {
        return {hexes.data() + offset[v], static_cast<std::size_t>(offset[v + 1] - offset[v])};
    }
};

/// threads > 1: the hexes in one contiguous block per thread, counted per block and placed after the
/// earlier blocks' (the same lists, ascending, as the sequential build; one extra count array per thread).
inline VertexHexes vertex_hexes(const HexMesh& m, int threads = 1) {
    VertexHexes r;
    const std::size_t np = m.points.size(), nh = m.hexes.size();
    const int t = std::min<int>(resolve_threads(threads), static_cast<int>(nh / 65536 + 1));
    if (t <= 1) {
        r.offset.assign(np + 1, 0);
        for (const Hex& h : m.hexes)
            for (Index v : h) ++r.offset[v + 1];
        for (std::size_t i = 1; i < r.offset.size(); ++i) r.offset[i] += r.offset[i - 1];
        r.hexes.resize(r.offset.back());
        std::vector<Index> fill(r.offset.begin(), r.offset.end() - 1);
        for (Index h = 0; h < m.num_hexes(); ++h)
            for (Index v : m.hexes[h]) r.hexes[fill[v]++] = h;
        return r;
    }
    const std::size_t nb = static_cast<std::size_t>(t);
    std::vector<std::vector<Index>> count(nb);
    auto blocks = [&](auto&& body) {  // body(block, first hex, end hex)
        parallel_blocks(nb, t, [&](std::size_t b, std::size_t, int) { body(b, nh * b / nb, nh * (b + 1) / nb); }, 1);
    };
    blocks([&](std::size_t b, std::size_t lo, std::size_t hi) {
        count[b].assign(np, 0);
        for (std::size_t h = lo; h < hi; ++h)
            for (Index v : m.hexes[h]) ++count[b][v];
    });
    r.offset.assign(np + 1, 0);
    parallel_for(np, t, [&](std::size_t v) {
        Index n = 0;
        for (std::size_t b = 0; b < nb; ++b) n += count[b][v];
        r.offset[v + 1] = n;
    }, 65536);
    for (std::size_t i = 1; i < r.offset.size(); ++i) r.offset[i] += r.offset[i - 1];
    parallel_for(np, t, [&](std::size_t v) {  // count[b][v] becomes block b's first slot for v
        Index at = r.offset[v];
        for (std::size_t b = 0; b < nb; ++b) {
            const Index n = count[b][v];
            count[b][v] = at;
            at += n;
        }
    }, 65536);
    r.hexes.resize(r.offset.back());
    blocks([&](std::size_t b, std::size_t lo, std::size_t hi) {
        for (std::size_t h = lo; h < hi; ++h)
            for (Index v : m.hexes[h]) r.hexes[count[b][v]++] = static_cast<Index>(h);
    });
    return r;
}

inline bool hex_has(const Hex& h, Index v) { return std::find(h.begin(), h.end(), v) != h.end(); }

/// The 12 edges of a hex as pairs of local corners (VTK corner order).
inline constexpr int hex_edge_corners[12][2] = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6},
                                                {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};

/// The lowest scaled Jacobian of the hexes around v (-1 for a degenerate hex, 1 when v has none).
inline double worst_scaled_jacobian_around(const HexMesh& m, const VertexHexes& vh, Index v) {
    double w = 1;
    for (Index h : vh.of(v)) {
        const HexJacobian J = hex_jacobian(m.corners(h));
        w = std::min(w, J.degenerate ? -1.0 : J.scaled_jacobian);
    }
    return w;
}

/// The vertices joined to v by a hex edge that are not on the boundary, ascending and unique, into out.
inline void interior_edge_neighbours(const HexMesh& m, const VertexHexes& vh, const std::vector<std::uint8_t>& on_boundary,
                                     Index v, std::vector<Index>& out) {
    out.clear();
    for (Index h : vh.of(v)) {
        const Hex& H = m.hexes[h];
        const int k = static_cast<int>(std::find(H.begin(), H.end(), v) - H.begin());
        for (const auto& e : hex_edge_corners)
            for (int s = 0; s < 2; ++s)
                if (e[s] == k && !on_boundary[H[e[1 - s]]]) out.push_back(H[e[1 - s]]);
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
}

/// nb[6*h+f]: the hex other than h containing the 4 corners of face f of h, or invalid_index.
inline std::vector<Index> face_neighbors(const HexMesh& m, const VertexHexes& vh, int threads) {
    std::vector<Index> nb(m.hexes.size() * 6, invalid_index);
    parallel_for(m.hexes.size(), threads, [&](std::size_t hi) {
        const Index h = static_cast<Index>(hi);
        for (int f = 0; f < 6; ++f) {
            const Quad q = m.face(h, f);
            for (Index g : vh.of(q[0])) {
                if (g == h) continue;
                const Hex& G = m.hexes[g];
                if (hex_has(G, q[1]) && hex_has(G, q[2]) && hex_has(G, q[3])) {
                    nb[6 * hi + f] = g;
                    break;
                }
            }
        }
    });
    return nb;
}

template <class S>
concept HasBatchSignedDistance = requires(const S& s, std::span<const Point> p, std::span<double> d) {
    s.signed_distances(p, d, 1);
};

/// Signed distances (negative inside) of many points, in parallel.
template <class Surface>
void signed_distances(const Surface& s, std::span<const Point> p, std::span<double> d, int threads) {
    if constexpr (HasBatchSignedDistance<Surface>) {
        s.signed_distances(p, d, threads);
    } else {
        parallel_for(p.size(), threads, [&](std::size_t i) { d[i] = s.signed_distance(p[i]); }, 256);
    }
}

inline Point hex_centroid(const HexMesh& m, Index h) {
    Point c = Point::Zero();
    for (Index v : m.hexes[h]) c += m.points[v];
    return c / 8.0;
}

/// Mean edge length of hex h (its "size").
inline double hex_size(const HexMesh& m, Index h) {
    double s = 0;
    for (const auto& e : hex_topology::edges) s += (m.points[m.hexes[h][e[0]]] - m.points[m.hexes[h][e[1]]]).norm();
    return s / 12.0;
}

/// Tiny union-find on a fixed small set.
struct SmallUnionFind {
    std::vector<int> p;
    void reset(int n) {
        p.resize(n);
        for (int i = 0; i < n; ++i) p[i] = i;
    }
    int find(int a) {
        while (p[a] != a) a = p[a] = p[p[a]];
        return a;
    }
    void unite(int a, int b) {
        a = find(a);
        b = find(b);
        if (a != b) p[std::max(a, b)] = std::min(a, b);
    }
};

}  // namespace detail
HEXGEN_NAMESPACE_END
