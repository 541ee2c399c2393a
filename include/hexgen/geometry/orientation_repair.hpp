// hexgen/geometry/orientation_repair.hpp
// Orientation repair of a triangle surface: consistent orientation per component, then outward.
//
// repair_orientation(surface, used, report, flip, threads)
//   surface  the triangles to repair in place (flipping a triangle swaps tri[1] and tri[2])
//   used     one flag per triangle: 0 = ignore (degenerate / duplicate), 1 = take part
//   report   receives components, closed_components, components_flipped, triangles_flipped,
//            flipped_triangles, boundary_edges, non_manifold_edges, orientation_conflicts
//   flip     false: only count (edges, components, conflicts), change nothing
// Method:
//   1. Edges of used triangles are grouped by their two vertex ids (bucketed by the smaller id, O(n)).
//      An edge of exactly two triangles is manifold; one triangle: boundary; more: non-manifold.
//   2. Flood fill over manifold edges (breadth first, seeds in triangle order): a neighbour that traverses the
//      shared edge in the same direction as the current triangle gets the opposite flip state. The result is
//      one patch ("component") per connected set; a manifold edge whose two triangles still disagree after the
//      fill is an orientation conflict (non-orientable patch).
//   3. Outward: a closed patch (no boundary / non-manifold edge, no conflict) is reversed when its signed
//      volume is negative. An open patch is reversed when the area-weighted generalised winding number of
//      the patch, sampled at up to 32 of its triangle centroids (the principal value: +1/2 for an outward
//      nearly closed sheet, -1/2 for an inward one), is below -1/4; when it is inconclusive (|mean| <= 1/4:
//      a small or flat patch, e.g. a piece cut off by non-manifold edges, whose own winding number says
//      nothing about the body) the orientation that keeps the larger input area unchanged is chosen.
// Nested closed shells are each made outward (positive volume), as specified for hexgen.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include "../core/parallel.hpp"
#include "../core/surface_mesh.hpp"
#include "detail/solid_angle.hpp"
#include "surface_report.hpp"

HEXGEN_NAMESPACE_BEGIN

namespace detail {

/// Manifold neighbour of every half-edge h = 3 t + k (from tri[k] to tri[(k+1)%3]):
/// >= 0 the opposite half-edge, -1 boundary, -2 non-manifold, -3 unused triangle.
struct EdgeAdjacency {
    std::vector<Index> neighbour;
    Index boundary_edges = 0;
    Index non_manifold_edges = 0;
};

inline EdgeAdjacency build_edge_adjacency(const SurfaceMesh& s, std::span<const std::uint8_t> used) {
    const Index nt = s.num_triangles(), nv = s.num_points();
    EdgeAdjacency adj;
    adj.neighbour.assign(static_cast<std::size_t>(nt) * 3, -3);
    std::vector<Index> start(static_cast<std::size_t>(nv) + 1, 0);
    auto lo_of = [&](Index h) {
        const Tri& t = s.triangles[h / 3];
        return std::min(t[h % 3], t[(h % 3 + 1) % 3]);
    };
    auto hi_of = [&](Index h) {
        const Tri& t = s.triangles[h / 3];
        return std::max(t[h % 3], t[(h % 3 + 1) % 3]);
    };
    for (Index t = 0; t < nt; ++t)
        if (used[t])
            for (int k = 0; k < 3; ++k) ++start[lo_of(3 * t + k) + 1];
    for (Index v = 0; v < nv; ++v) start[v + 1] += start[v];
    std::vector<Index> fill(start.begin(), start.end() - 1);
    std::vector<Index> bucket(static_cast<std::size_t>(start[nv]));
    for (Index t = 0; t < nt; ++t)
        if (used[t])
            for (int k = 0; k < 3; ++k) bucket[fill[lo_of(3 * t + k)]++] = 3 * t + k;
    for (Index v = 0; v < nv; ++v) {
        Index* b = bucket.data() + start[v];
        const Index m = start[v + 1] - start[v];
        // insertion sort by (hi, h): buckets are small (the valence of v)
        for (Index i = 1; i < m; ++i) {
            const Index x = b[i];
            const Index hx = hi_of(x);
            Index j = i - 1;
            while (j >= 0 && (hi_of(b[j]) > hx || (hi_of(b[j]) == hx && b[j] > x))) {
                b[j + 1] = b[j];
                --j;
            }
            b[j + 1] = x;
        }
        for (Index i = 0; i < m;) {
            Index j = i + 1;
            const Index hi = hi_of(b[i]);
            while (j < m && hi_of(b[j]) == hi) ++j;
            const Index g = j - i;
            if (g == 1) {
                adj.neighbour[b[i]] = -1;
                ++adj.boundary_edges;
            } else if (g == 2) {
                adj.neighbour[b[i]] = b[i + 1];
                adj.neighbour[b[i + 1]] = b[i];
            } else {
                for (Index q = i; q < j; ++q) adj.neighbour[b[q]] = -2;
                ++adj.non_manifold_edges;
            }
            i = j;
        }
    }
    return adj;
}

}  // namespace detail

/// Makes each patch of used triangles consistently oriented and outward (see the file comment).
inline void repair_orientation(SurfaceMesh& s, std::span<const std::uint8_t> used, SurfaceReport& report,
                               bool flip = true, int threads = 1) {
    const Index nt = s.num_triangles();
    const detail::EdgeAdjacency adj = detail::build_edge_adjacency(s, used);
    report.boundary_edges = adj.boundary_edges;
    report.non_manifold_edges = adj.non_manifold_edges;

    auto from = [&](Index h) { return s.triangles[h / 3][h % 3]; };
    std::vector<std::uint8_t> fl(static_cast<std::size_t>(nt), 0);
    std::vector<Index> comp(static_cast<std::size_t>(nt), invalid_index);
    std::vector<Index> order;  // triangles in fill order, patch after patch
    std::vector<Index> comp_begin;
    order.reserve(static_cast<std::size_t>(nt));
    for (Index seed = 0; seed < nt; ++seed) {
        if (!used[seed] || comp[seed] != invalid_index) continue;
        const Index c = static_cast<Index>(comp_begin.size());
        comp_begin.push_back(static_cast<Index>(order.size()));
        comp[seed] = c;
        order.push_back(seed);
        for (std::size_t q = comp_begin.back(); q < order.size(); ++q) {
            const Index t = order[q];
            for (int k = 0; k < 3; ++k) {
                const Index h = 3 * t + k, n = adj.neighbour[h];
                if (n < 0) continue;
                const Index t2 = n / 3;
                if (comp[t2] != invalid_index) continue;
                const bool same_dir = from(h) == from(n);
                comp[t2] = c;
                fl[t2] = static_cast<std::uint8_t>(fl[t] ^ (same_dir ? 1 : 0));
                order.push_back(t2);
            }
        }
    }
    const Index nc = static_cast<Index>(comp_begin.size());
    comp_begin.push_back(static_cast<Index>(order.size()));
    std::vector<std::uint8_t> open(static_cast<std::size_t>(nc), 0);
    Index conflicts = 0;
    for (Index t = 0; t < nt; ++t) {
        if (!used[t]) continue;
        for (int k = 0; k < 3; ++k) {
            const Index h = 3 * t + k, n = adj.neighbour[h];
            if (n < 0) {
                open[comp[t]] = 1;
                continue;
            }
            if (n < h) continue;
            const bool same_dir = from(h) == from(n);
            if (((fl[t] ^ fl[n / 3]) != 0) != same_dir) {
                ++conflicts;
                open[comp[t]] = 1;
            }
        }
    }
    report.components = nc;
    report.orientation_conflicts = conflicts;
    report.closed_components = static_cast<Index>(std::count(open.begin(), open.end(), std::uint8_t{0}));
    report.components_flipped = 0;
    report.orientation_repaired = flip;
    if (!flip) {
        report.triangles_flipped = 0;
        report.flipped_triangles.clear();
        return;
    }

    auto corner = [&](Index t, int k) -> const Point& {
        const Tri& tr = s.triangles[t];
        if (fl[t] && k) return s.points[tr[3 - k]];
        return s.points[tr[k]];
    };
    for (Index c = 0; c < nc; ++c) {
        const Index b = comp_begin[c], e = comp_begin[c + 1];
        bool reverse = false;
        if (!open[c]) {
            const Point o = corner(order[b], 0);
            double vol = 0;
            for (Index q = b; q < e; ++q) {
                const Index t = order[q];
                vol += (corner(t, 0) - o).dot((corner(t, 1) - o).cross(corner(t, 2) - o));
            }
            reverse = vol < 0;
        } else {
            const Index m = e - b;
            const Index samples = std::min<Index>(m, 32);
            std::vector<double> score(static_cast<std::size_t>(samples), 0.0), area(samples, 0.0);
            parallel_for(static_cast<std::size_t>(samples), threads, [&](std::size_t i) {
                const Index ts = order[b + static_cast<Index>(static_cast<std::int64_t>(i) * m / samples)];
                const Point cen = (corner(ts, 0) + corner(ts, 1) + corner(ts, 2)) / 3.0;
                double w = 0;
                for (Index q = b; q < e; ++q) {
                    const Index t = order[q];
                    if (t == ts) continue;
                    w += detail::triangle_solid_angle(cen, corner(t, 0), corner(t, 1), corner(t, 2));
                }
                const double a = 0.5 * (corner(ts, 1) - corner(ts, 0)).cross(corner(ts, 2) - corner(ts, 0)).norm();
                area[i] = a;
                score[i] = a * w * detail::inv_four_pi;
            }, 1);
            double sc = 0, ar = 0;
            for (Index i = 0; i < samples; ++i) {
                sc += score[i];
                ar += area[i];
            }
            if (std::abs(sc) > 0.25 * ar) {
                reverse = sc < 0;
            } else {
                double kept = 0, changed = 0;
                for (Index q = b; q < e; ++q) {
                    const Index t = order[q];
                    const double a = 0.5 * (corner(t, 1) - corner(t, 0)).cross(corner(t, 2) - corner(t, 0)).norm();
                    (fl[t] ? changed : kept) += a;
                }
                reverse = changed > kept;
            }
        }
        if (reverse) {
            ++report.components_flipped;
            for (Index q = b; q < e; ++q) fl[order[q]] ^= 1;
        }
    }
    report.flipped_triangles.clear();
    for (Index t = 0; t < nt; ++t)
        if (fl[t]) {
            std::swap(s.triangles[t][1], s.triangles[t][2]);
            report.flipped_triangles.push_back(t);
        }
    report.triangles_flipped = static_cast<Index>(report.flipped_triangles.size());
}

HEXGEN_NAMESPACE_END
