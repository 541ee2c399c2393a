// hexgen/quality/hex_metrics.hpp
// Per-hex geometric measures other than the scaled Jacobian (see scaled_jacobian.hpp for that one).
//
//   hex_edge_lengths(corners)  shortest and longest of the 12 edges (hex_topology::edges)
//   hex_edge_ratio(corners)    longest / shortest edge (Verdict / VTK "HexEdgeRatio"): 1 for a cube,
//                              +infinity for a hex with a zero-length edge
//   hex_volume(corners)        signed volume from the 24-tetrahedron split (each face fanned around its
//                              centre, every triangle coned to the body centre): exact for trilinear hexes
//                              with planar faces and well defined for warped (non-planar) faces; positive for
//                              a right-handed hex, negative for an inside-out one
//   edge_ratios(mesh, threads) hex_edge_ratio of every hex, in hex order (parallel, deterministic)
//   hex_volumes(mesh, threads) hex_volume of every hex
// Input corners are in VTK order (core/hex_topology.hpp).
#pragma once
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "../core/hex_mesh.hpp"
#include "../core/hex_topology.hpp"
#include "../core/parallel.hpp"
#include "../core/types.hpp"

HEXGEN_NAMESPACE_BEGIN

/// Shortest and longest edge of a hex.
struct HexEdgeLengths {
    double min = 0.0;  ///< shortest of the 12 edges
    double max = 0.0;  ///< longest of the 12 edges
};

/// Shortest and longest of the 12 edges.
inline HexEdgeLengths hex_edge_lengths(const std::array<Point, 8>& P) {
    double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
    for (const auto& e : hex_topology::edges) {
        const double l2 = (P[e[1]] - P[e[0]]).squaredNorm();
        lo = std::min(lo, l2);
        hi = std::max(hi, l2);
    }
    return {std::sqrt(lo), std::sqrt(hi)};
}

/// Longest over shortest edge; +infinity when the shortest edge has zero length.
inline double hex_edge_ratio(const std::array<Point, 8>& P) {
    const HexEdgeLengths l = hex_edge_lengths(P);
    if (!(l.min > 0.0)) return std::numeric_limits<double>::infinity();
    return l.max / l.min;
}

/// Signed volume of a hex by the 24-tetrahedron split around the face centres and the body centre.
inline double hex_volume(const std::array<Point, 8>& P) {
    Point c = Point::Zero();
    for (const Point& p : P) c += p;
    c /= 8.0;
    double six_v = 0.0;
    for (const auto& f : hex_topology::faces) {
        const Vec3 a = P[f[0]] - c, b = P[f[1]] - c, d = P[f[2]] - c, e = P[f[3]] - c;
        const Vec3 fc = 0.25 * (a + b + d + e);
        six_v += fc.dot(a.cross(b)) + fc.dot(b.cross(d)) + fc.dot(d.cross(e)) + fc.dot(e.cross(a));
    }
    return six_v / 6.0;
}

/// hex_edge_ratio of every hex (hex order).
inline std::vector<double> edge_ratios(const HexMesh& mesh, int threads = 0) {
    std::vector<double> r(mesh.hexes.size());
    parallel_for(mesh.hexes.size(), threads, [&](std::size_t h) { r[h] = hex_edge_ratio(mesh.corners(static_cast<Index>(h))); });
    return r;
}

/// hex_volume of every hex (hex order).
inline std::vector<double> hex_volumes(const HexMesh& mesh, int threads = 0) {
    std::vector<double> r(mesh.hexes.size());
    parallel_for(mesh.hexes.size(), threads, [&](std::size_t h) { r[h] = hex_volume(mesh.corners(static_cast<Index>(h))); });
    return r;
}

HEXGEN_NAMESPACE_END
