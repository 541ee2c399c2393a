// hexgen/boundary/core_boundary_smooth.hpp
// Smoothing of the core boundary before the projection: the stepped boundary of a rhombic-dodecahedral core
// has quads facing many directions around one vertex, so no direction is seen from all of them and the
// projected buffer hexes fold. Moving each boundary vertex toward the mean of its boundary neighbours
// (umbrella step) flattens the steps; a move is kept only when the hexes around the vertex keep a scaled
// Jacobian of at least min(min_quality, their worst before the move).
//
// Input:  a HexMesh whose `boundary` lists the boundary quads (as clear_buffer_zone leaves it).
// Output: the points of its boundary vertices moved in place; CoreSmoothReport { moves, rounds }.
// Sequential (Gauss-Seidel, vertex order): deterministic and independent of the thread count.
//
// Usage:
//   CoreSmoothReport r = smooth_core_boundary(core, {.rounds = 5});
#pragma once
#include <algorithm>
#include <cstdint>
#include <vector>

#include "../core/error.hpp"
#include "../core/hex_mesh.hpp"
#include "detail/hex_adjacency.hpp"

HEXGEN_NAMESPACE_BEGIN

struct CoreSmoothOptions {
    int rounds = 5;            ///< passes over the boundary vertices (0: off). Default 5.
    double step = 0.5;         ///< fraction of the way to the neighbours' mean per pass, in (0, 1]. Default 0.5.
    double min_quality = 0.2;  ///< a move may not take the hexes around the vertex below min(this, before). Default 0.2.
};

struct CoreSmoothReport {
    Index moves = 0;  ///< accepted vertex moves over all passes
    int rounds = 0;   ///< passes run
};

inline CoreSmoothReport smooth_core_boundary(HexMesh& m, const CoreSmoothOptions& opt = {}) {
    using namespace detail;
    CoreSmoothReport rep;
    if (opt.rounds <= 0 || m.boundary.empty()) return rep;
    if (!(opt.step > 0 && opt.step <= 1)) throw Error("core boundary smoothing: step must be in (0, 1]");
    // boundary neighbours through quad edges (CSR, unique)
    std::vector<std::pair<Index, Index>> e;
    e.reserve(8 * m.boundary.size());
    for (const BoundaryQuad& q : m.boundary)
        for (int k = 0; k < 4; ++k) {
            e.emplace_back(q.nodes[k], q.nodes[(k + 1) % 4]);
            e.emplace_back(q.nodes[(k + 1) % 4], q.nodes[k]);
        }
    std::sort(e.begin(), e.end());
    e.erase(std::unique(e.begin(), e.end()), e.end());
    std::vector<Index> verts;
    for (std::size_t i = 0; i < e.size(); ++i)
        if (i == 0 || e[i].first != e[i - 1].first) verts.push_back(e[i].first);
    const VertexHexes vh = vertex_hexes(m);
    for (int r = 0; r < opt.rounds; ++r) {
        ++rep.rounds;
        Index moved = 0;
        std::size_t i = 0;
        for (Index v : verts) {
            while (i < e.size() && e[i].first < v) ++i;
            Point mean = Point::Zero();
            int n = 0;
            for (std::size_t j = i; j < e.size() && e[j].first == v; ++j, ++n) mean += m.points[e[j].second];
            if (n < 3) continue;
            mean /= n;
            const Point old = m.points[v];
            const Point target = old + opt.step * (mean - old);
            if ((target - old).squaredNorm() < 1e-24 * (1 + old.squaredNorm())) continue;
            const double before = worst_scaled_jacobian_around(m, vh, v);
            m.points[v] = target;
            const double after = worst_scaled_jacobian_around(m, vh, v);
            if (after >= std::min(opt.min_quality, before) && after > 0) {
                ++moved;
            } else {
                m.points[v] = old;
            }
        }
        rep.moves += moved;
        if (moved == 0) break;
    }
    return rep;
}

HEXGEN_NAMESPACE_END
