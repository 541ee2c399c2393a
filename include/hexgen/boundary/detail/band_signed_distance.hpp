// hexgen/boundary/detail/band_signed_distance.hpp (private)
// Signed distances of a hex mesh's vertices where they matter: exact within a band around the surface,
// only a sign and a lower bound beyond it. Used by the buffer-zone clearance, whose rules compare a vertex's
// distance with thresholds below the band (eps_s(v), the distance to the centroids of its hexes) and use
// nothing but the sign beyond them.
//
//   band_signed_distances(mesh, surface, vh, band, dist, threads)
//     band[v] > 0: dist[v] = the exact signed distance (negative inside) when |d(v)| < band[v], else
//     sign(v) * band[v] (so |dist[v]| <= |d(v)| and a comparison with anything below band[v] comes out as
//     with the exact value). The sign is the winding-number sign (winding >= 0.5: inside) of the surface.
//
// For a surface with the batch queries of geometry/SurfaceIndex (distances_within, winding_numbers,
// surface(), uses_triangle) the search for the closest triangle stops at band[v]. When, in addition, the
// used triangles form a closed oriented surface (every directed edge a->b used as often as b->a), its exact
// generalised winding number is an integer that changes only across the surface, so it is the same at both
// ends of a hex edge whose vertices are both beyond the band (band[v] >= 2.5 x the distance from v to the
// centroids of its hexes > the edge length: the edge stays in a ball that holds no surface point). Such
// vertices are grouped into edge-connected components and the winding number is evaluated once per
// component (at its lowest vertex), the others take its sign; the vertices within the band get their own.
// The fast winding number errs by at most 0.06 farther than 1% of the diagonal on the public closed models
// (geometry/surface_index.hpp), well inside the 0.5 margin: callers keep band[v] >= 1% of the diagonal, and
// the sign is then the one the approximation gives at every such vertex. Other surfaces: every vertex gets
// its own winding number (or signed_distance(p) for a surface without the batch queries).
// Deterministic: the components and their lowest vertices do not depend on the thread count.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <span>
#include <vector>

#include "../../core/hex_mesh.hpp"
#include "../../core/parallel.hpp"
#include "../../core/surface_mesh.hpp"
#include "hex_adjacency.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail {

template <class S>
concept HasBandQueries = requires(const S& s, std::span<const Point> p, std::span<const double> b, std::span<double> d, Index t) {
    s.distances_within(p, b, d, 1);
    s.winding_numbers(p, d, 1);
    s.surface();
    { s.uses_triangle(t) } -> std::convertible_to<bool>;
};

/// True when the used triangles of s form a closed oriented surface: every directed edge a->b is used
/// exactly as often as b->a (then the exact winding number is an integer away from the surface).
template <class S>
bool used_triangles_closed(const S& s) {
    const SurfaceMesh& m = s.surface();
    std::vector<std::uint64_t> fwd, rev;
    fwd.reserve(3 * m.triangles.size());
    rev.reserve(3 * m.triangles.size());
    for (Index t = 0; t < m.num_triangles(); ++t) {
        if (!s.uses_triangle(t)) continue;
        const Tri& tr = m.triangles[t];
        for (int k = 0; k < 3; ++k) {
            const auto a = static_cast<std::uint64_t>(static_cast<std::uint32_t>(tr[k]));
            const auto b = static_cast<std::uint64_t>(static_cast<std::uint32_t>(tr[(k + 1) % 3]));
            fwd.push_back((a << 32) | b);
            rev.push_back((b << 32) | a);
        }
    }
    if (fwd.empty()) return false;
    std::sort(fwd.begin(), fwd.end());
    std::sort(rev.begin(), rev.end());
    return fwd == rev;
}

/// See the header comment. min_band.size() == dist.size() == mesh.points.size(); vh = vertex_hexes(mesh).
template <class Surface>
void band_signed_distances(const HexMesh& mesh, const Surface& surface, const VertexHexes& vh, std::span<const double> min_band,
                           std::span<double> dist, int threads) {
    const std::size_t np = mesh.points.size();
    HEXGEN_ASSERT(min_band.size() == np && dist.size() == np, "band_signed_distances: sizes differ");
    const std::span<const Point> pts(mesh.points);
    if constexpr (!HasBandQueries<Surface>) {
        (void)vh;
        signed_distances(surface, pts, dist, threads);
    } else {
        // the band: max(min_band, 2.5 x the farthest centroid of v's hexes, 1% of the surface's diagonal)
        const double floor = 0.01 * surface.diagonal();
        std::vector<double> band(np);
        parallel_for(np, threads, [&](std::size_t v) {
            double r = 0;
            for (Index h : vh.of(static_cast<Index>(v))) {
                Point c = Point::Zero();
                for (Index w : mesh.hexes[h]) c += pts[w];
                r = std::max(r, (pts[v] - c / 8.0).norm());
            }
            band[v] = std::max({min_band[v], 2.5 * r, floor});
        }, 4096);
        surface.distances_within(pts, std::span<const double>(band), dist, threads);  // +inf beyond the band
        auto beyond = [&](Index v) { return !(dist[v] < std::numeric_limits<double>::infinity()); };
        // which vertices need their own winding number: all, or (closed surface) those within the band and
        // the lowest vertex of each edge-connected component of the vertices beyond it
        std::vector<Index> root(np);
        std::iota(root.begin(), root.end(), Index{0});
        if (used_triangles_closed(surface)) {
            auto find = [&](Index a) {
                while (root[a] != a) a = root[a] = root[root[a]];
                return a;
            };
            for (const Hex& H : mesh.hexes)
                for (const auto& e : hex_edge_corners) {
                    const Index a = H[e[0]], b = H[e[1]];
                    if (!beyond(a) || !beyond(b)) continue;
                    // the guard of the header comment (true by the band's definition; kept as the invariant)
                    if (!((pts[a] - pts[b]).norm() < std::max(band[a], band[b]))) continue;
                    const Index ra = find(a), rb = find(b);
                    if (ra != rb) root[std::max(ra, rb)] = std::min(ra, rb);  // a root is its component's lowest vertex
                }
            for (std::size_t v = 0; v < np; ++v) root[v] = find(static_cast<Index>(v));
        }
        std::vector<Point> q;
        for (std::size_t v = 0; v < np; ++v)
            if (root[v] == static_cast<Index>(v)) q.push_back(pts[v]);
        std::vector<double> w(q.size());
        surface.winding_numbers(std::span<const Point>(q), std::span<double>(w), threads);
        std::vector<std::uint8_t> inside(np, 0);
        for (std::size_t v = 0, i = 0; v < np; ++v)
            if (root[v] == static_cast<Index>(v)) inside[v] = w[i++] >= 0.5;
        parallel_for(np, threads, [&](std::size_t v) {
            const double m = beyond(static_cast<Index>(v)) ? band[v] : dist[v];
            dist[v] = inside[root[v]] ? -m : m;
        }, 4096);
    }
}

}  // namespace detail
HEXGEN_NAMESPACE_END
