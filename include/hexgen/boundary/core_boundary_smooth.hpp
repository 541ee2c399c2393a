// hexgen/boundary/core_boundary_smooth.hpp
// Smoothing of the core boundary before the projection: the stepped boundary of a rhombic-dodecahedral core
// has quads facing many directions around one vertex, so no direction is seen from all of them and the
// projected buffer hexes fold. Moving each boundary vertex toward the mean of its boundary neighbours
// (umbrella step) flattens the steps; a move is kept only when the hexes around the vertex keep a scaled
// Jacobian of at least min(min_quality, their worst before the move).
//
// With a surface (anything with unsigned_distance(Point)), a move is also refused when it takes the vertex
// farther from the surface than the farthest of itself and its boundary neighbours: the steps are flattened
// without the core shrinking away from thin parts, tips and corners, which the buffer layer then cannot reach;
// and a vertex moves only where the core is more than one cell thick (a hex around it has an interior vertex), or,
// with CoreSmoothOptions::thin_rise >= 0, where it stays within a band above its starting distance.
//
// Input:  a HexMesh whose `boundary` lists the boundary quads (as clear_buffer_zone leaves it).
// Output: the points of its boundary vertices moved in place; CoreSmoothReport { moves, rounds }.
// Gauss-Seidel in vertex order, run in parallel by levels of movable vertices that share no hex (see the level
// comment in the code): the same result as the sequential sweep, on any thread count.
//
// Usage:
//   CoreSmoothReport r = smooth_core_boundary(core, {.rounds = 5});
//   CoreSmoothReport r = smooth_core_boundary(core, {.rounds = 10}, surface_index);  // distance-guarded
#pragma once
#include <algorithm>
#include <exception>
#include <cstdint>
#include <type_traits>
#include <vector>

#include "../core/error.hpp"
#include "../core/hex_mesh.hpp"
#include "../core/parallel.hpp"
#include "../quality/scaled_jacobian.hpp"
#include "detail/hex_adjacency.hpp"

HEXGEN_NAMESPACE_BEGIN

struct CoreSmoothOptions {
    int rounds = 5;            ///< passes over the boundary vertices (0: off). Default 5.
    double step = 0.5;         ///< fraction of the way to the neighbours' mean per pass, in (0, 1]. Default 0.5.
    double min_quality = 0.2;  ///< a move may not take the hexes around the vertex below min(this, before). Default 0.2.
    /// With a surface: a move may not take the vertex's closest surface point farther than this many of its mean
    /// boundary edge lengths from the closest point of its starting position (a core tip or corner would slide
    /// back along a thin sheet while its distance to the sheet stays the same). Default 0.5.
    double max_slide = 0.5;
    /// With a surface, where the core is one cell thick (no hex around the vertex has an interior vertex: thin
    /// parts, slab rims, ear tips): a move may leave the vertex at most this many of its mean boundary edge lengths
    /// farther from the surface than its starting position (a band above the start, over all rounds: the thin
    /// part's boundary may flatten, its rims and tips are not pulled in by more than the band). Negative: such
    /// vertices do not move (the rule before; the default, CoreStage keeps it: see its smooth_octree).
    double thin_rise = -1;
    int threads = 1;  ///< threads for the distance queries and the moves (the result does not depend on it). Default 1.
};

struct CoreSmoothReport {
    Index moves = 0;  ///< accepted vertex moves over all passes
    int rounds = 0;   ///< passes run
};

namespace detail {
struct NoSurfaceGuard {};
/// No move constraint (see `constraint` below).
struct NoCoreMoveConstraint {
    bool adjust(Index, const Point&, Point&) const { return true; }
};
}  // namespace detail

/// `constraint` (optional): anything with bool adjust(Index v, const Point& old, Point& target) const, asked before
/// every move: false keeps v where it is, otherwise it may change the target (sharp features:
/// features/feature_core_constraint.hpp). The guards above apply to the adjusted target. With a constraint the
/// sweep runs on one thread (adjust may read anything, so the levels' independence is not known).
template <class Surface = detail::NoSurfaceGuard, class Constraint = detail::NoCoreMoveConstraint>
CoreSmoothReport smooth_core_boundary(HexMesh& m, const CoreSmoothOptions& opt = {}, const Surface& surface = {},
                                      const Constraint& constraint = {}) {
    constexpr bool guarded = !std::is_same_v<Surface, detail::NoSurfaceGuard>;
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
    std::vector<std::size_t> first;  // verts[k]'s neighbours are e[first[k]] .. e[first[k + 1] - 1]
    for (std::size_t i = 0; i < e.size(); ++i)
        if (i == 0 || e[i].first != e[i - 1].first) {
            verts.push_back(e[i].first);
            first.push_back(i);
        }
    first.push_back(e.size());
    const VertexHexes vh = vertex_hexes(m, opt.threads);
    // guarded: only vertices with an interior vertex in a hex around them move (where the core is one cell
    // thin, at thin parts and slab rims, every move shortens what the buffer layer has to reach across)
    std::vector<std::uint8_t> on_boundary(m.points.size(), 0), thick(m.points.size(), 1);
    if constexpr (guarded) {
        for (Index v : verts) on_boundary[v] = 1;
        parallel_for(verts.size(), opt.threads, [&](std::size_t k) {
            const Index v = verts[k];
            bool any = false;
            for (Index h : vh.of(v))
                for (Index w : m.hexes[h]) any = any || !on_boundary[w];
            thick[v] = any;
        }, 4096);
    }
    std::vector<double> dist;  // guarded: current distance to the surface per point (boundary vertices only)
    std::vector<Point> foot;   // guarded: the closest surface point of the starting position
    std::vector<double> dist0; // guarded: the distance of the starting position
    if constexpr (guarded) {
        dist.assign(m.points.size(), 0.0);
        foot.assign(m.points.size(), Point::Zero());
        parallel_for_dynamic(verts.size(), opt.threads, [&](std::size_t k) {
            const Index v = verts[k];
            const auto c = surface.closest_point(m.points[v]);
            dist[v] = c.distance;
            foot[v] = c.point;
        }, 256);
        dist0 = dist;
    }
    // The vertices that may move (three or more boundary neighbours; guarded: the core is thick there), in
    // vertex order, and their levels: level(v) = 1 + the highest level of the movers before v that share a hex
    // with v (0 when none). A mover reads and writes only the points (and distances) of vertices sharing a hex
    // with it, so running the levels in turn, the movers of one level in parallel, gives every mover the
    // positions the sequential sweep gives it (the movers before it that it sees have moved, those after it
    // have not): the same result as the sequential Gauss-Seidel sweep, on any thread count.
    std::vector<std::size_t> movers;
    for (std::size_t k = 0; k < verts.size(); ++k)
        if (first[k + 1] - first[k] >= 3 && (thick[verts[k]] || (guarded && opt.thin_rise >= 0))) movers.push_back(k);
    std::vector<std::size_t> by_level, level_start;  // movers sorted by (level, vertex)
    {
        std::vector<int> level(m.points.size(), -1);
        int levels = 0;
        for (std::size_t k : movers) {
            const Index v = verts[k];
            int l = 0;
            for (Index h : vh.of(v))
                for (Index w : m.hexes[h])
                    if (w != v) l = std::max(l, level[w] + 1);
            level[v] = l;
            levels = std::max(levels, l + 1);
        }
        level_start.assign(static_cast<std::size_t>(levels) + 1, 0);
        for (std::size_t k : movers) ++level_start[static_cast<std::size_t>(level[verts[k]]) + 1];
        for (std::size_t l = 1; l < level_start.size(); ++l) level_start[l] += level_start[l - 1];
        by_level.resize(movers.size());
        std::vector<std::size_t> fill(level_start.begin(), level_start.end() - 1);
        for (std::size_t k : movers) by_level[fill[static_cast<std::size_t>(level[verts[k]])]++] = k;
    }
    std::vector<std::uint8_t> moved_flag(verts.size(), 0);
    // the scaled Jacobian of every hex (-1 when degenerate), kept up to date by the accepted moves: a move reads
    // its hexes' values before it from here instead of computing them again (the same values: a hex changes only
    // when one of its vertices moves, and movers of one level share no hex, so no one else writes them meanwhile)
    auto hex_value = [&](Index h) {
        const HexJacobian J = hex_jacobian(m.corners(h));
        return J.degenerate ? -1.0 : J.scaled_jacobian;
    };
    std::vector<double> hq(m.hexes.size());
    parallel_for(m.hexes.size(), opt.threads, [&](std::size_t h) { hq[h] = hex_value(static_cast<Index>(h)); }, 4096);
    // one mover's move: true when taken
    auto move = [&](std::size_t k) {
        const Index v = verts[k];
        Point mean = Point::Zero();
        double reach = guarded ? dist[v] : 0.0;  // the farthest of v and its neighbours from the surface
        double edge = 0;                          // the sum of its boundary edge lengths
        const std::size_t n = first[k + 1] - first[k];
        for (std::size_t j = first[k]; j < first[k + 1]; ++j) {
            mean += m.points[e[j].second];
            if constexpr (guarded) {
                reach = std::max(reach, dist[e[j].second]);
                edge += (m.points[e[j].second] - m.points[v]).norm();
            }
        }
        mean /= static_cast<double>(n);
        const Point old = m.points[v];
        Point target = old + opt.step * (mean - old);
        if (!constraint.adjust(v, old, target)) return false;
        if ((target - old).squaredNorm() < 1e-24 * (1 + old.squaredNorm())) return false;
        double d_target = 0;
        if constexpr (guarded) {
            const auto c = surface.closest_point(target);
            if (c.distance > reach || (c.point - foot[v]).norm() > opt.max_slide * edge / static_cast<double>(n)) return false;
            if (!thick[v] && c.distance > dist0[v] + opt.thin_rise * edge / static_cast<double>(n)) return false;
            d_target = c.distance;
        }
        // taken when the worst hex around v stays >= min(min_quality, its value before) and > 0
        // (as worst_scaled_jacobian_around: min(1, the values), a NaN value ignored); stops at the first hex below
        double before = 1;
        for (Index h : vh.of(v)) before = std::min(before, hq[h]);
        const double bound = std::min(opt.min_quality, before);
        if (!(bound <= 1)) return false;
        m.points[v] = target;
        thread_local std::vector<double> after;
        after.clear();
        for (Index h : vh.of(v)) {
            const double x = hex_value(h);
            if (x < bound || x <= 0) {
                m.points[v] = old;
                return false;
            }
            after.push_back(x);
        }
        std::size_t i = 0;
        for (Index h : vh.of(v)) hq[h] = after[i++];
        if constexpr (guarded) dist[v] = d_target;
        return true;
    };
    const int team = std::is_same_v<Constraint, detail::NoCoreMoveConstraint>
                         ? std::min<int>(resolve_threads(opt.threads), static_cast<int>(movers.size() / 512 + 1))
                         : 1;
    for (int r = 0; r < opt.rounds; ++r) {
        ++rep.rounds;
        Index moved = 0;
        if (team <= 1) {
            for (std::size_t k : movers) moved += move(k) ? 1 : 0;
        } else {
            // one team per round; the threads split each level and meet after it; a run of small levels (fewer
            // than 32 movers each) is done by one thread, and the team meets once after the run
            SpinBarrier sync(team);
            std::vector<std::exception_ptr> failed(static_cast<std::size_t>(team));  // kept until every level ran (the barrier)
            parallel_blocks(static_cast<std::size_t>(team), team, [&](std::size_t b, std::size_t, int) {
                const std::size_t t = static_cast<std::size_t>(team), nl = level_start.size() - 1;
                auto run = [&](std::size_t from, std::size_t to) {
                    try {
                        for (std::size_t i = from; i < to; ++i) moved_flag[by_level[i]] = move(by_level[i]) ? 1 : 0;
                    } catch (...) {
                        if (!failed[b]) failed[b] = std::current_exception();
                    }
                };
                for (std::size_t l = 0; l < nl;) {
                    const std::size_t lo = level_start[l], n = level_start[l + 1] - lo;
                    if (n >= 32) {
                        run(lo + n * b / t, lo + n * (b + 1) / t);
                        ++l;
                    } else {
                        std::size_t l2 = l + 1;
                        while (l2 < nl && level_start[l2 + 1] - level_start[l2] < 32) ++l2;
                        if (b == 0) run(lo, level_start[l2]);
                        l = l2;
                    }
                    sync.wait();
                }
            }, 1);
            for (const auto& f : failed)
                if (f) std::rethrow_exception(f);
            for (std::size_t k : movers) moved += moved_flag[k];
        }
        rep.moves += moved;
        if (moved == 0) break;
    }
    return rep;
}

HEXGEN_NAMESPACE_END
