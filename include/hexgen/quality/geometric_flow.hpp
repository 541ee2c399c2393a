// hexgen/quality/geometric_flow.hpp
// Geometric flow: a few sweeps of volume-weighted Laplacian smoothing that never lowers the local minimum
// scaled Jacobian (Zhang, Bajaj et al. style "geometric flow" for hex meshes).
//
//   template <class Surface>
//   GeometricFlowReport geometric_flow(HexMesh& mesh, const Surface& surface, const GeometricFlowOptions& = {});
//
// Input: a hex mesh (mesh.boundary computed when empty) and a surface projector (`closest_point(p).point`).
// Output: mesh.points changed in place.
// Each sweep moves the *active* vertices (those of hexes with scaled Jacobian below active_below, dilated
// by active_rings rings) colour by colour:
//   interior vertex x -> sum_h V_h c_h / sum_h V_h   (c_h, V_h: centroid and volume of the incident hexes)
//   boundary vertex x -> sum_q A_q c_q / sum_q A_q   (incident boundary quads), tangential part only, then
//                        re-projected onto the surface.
// The move is scaled by `relaxation`; if it would lower the minimum scaled Jacobian of the incident hexes
// below their current minimum (or, with require_mean_gain, their mean; or push the boundary further than
// max_deviation from the surface), it is halved (up to 2 times) and otherwise refused. Deterministic on any
// thread count (colour-by-colour updates). After the first sweep only vertices that moved or share a hex with
// one that moved stay active; stops after `iterations` sweeps or when nothing moves.
#pragma once
#include <limits>
#include <type_traits>
#include <vector>

#include "detail/smooth_common.hpp"

HEXGEN_NAMESPACE_BEGIN

struct GeometricFlowOptions {
    int iterations = 6;               ///< sweeps (iteration budget)
    double relaxation = 0.8;          ///< fraction of the Laplacian move taken at first
    double active_below = 0.95;       ///< hexes with scaled Jacobian below this make their vertices active
    int active_rings = 1;             ///< rings of neighbours added to the active set
    bool move_boundary = true;        ///< false: boundary vertices stay where they are
    double min_move = 1e-4;           ///< a move shorter than this x local edge length counts as converged
    bool require_mean_gain = true;    ///< also refuse moves that lower the mean scaled Jacobian of the incident hexes
    double max_deviation = std::numeric_limits<double>::infinity();  ///< boundary moves may not take the local
                                      ///< surface deviation (quad centres / edge midpoints to surface) above this
    int threads = 0;                  ///< worker threads (<= 0: all hardware threads); results do not depend on it
    double max_seconds = 60.0;        ///< safety-net time budget (<= 0: none)
    std::vector<std::uint8_t> locked; ///< per vertex, 1 = never move
    const CurveSlide* slide = nullptr; ///< locked vertices it lists slide along their curve (curve_slide.hpp). Default none.
};

struct GeometricFlowReport {
    Index active_vertices = 0;     ///< vertices considered
    Index vertices_moved = 0;      ///< distinct vertices moved at least once
    Index moves = 0;               ///< accepted moves over all sweeps
    Index refused = 0;             ///< moves refused because they lowered the local minimum
    int iterations = 0;            ///< sweeps run
    bool time_budget_hit = false;  ///< stopped by max_seconds
};

template <class Surface>
GeometricFlowReport geometric_flow(HexMesh& mesh, const Surface& surface, const GeometricFlowOptions& opt = {},
                                   const detail::SmoothTopology* topology = nullptr) {
    GeometricFlowReport r;
    detail::ensure_boundary(mesh);
    std::optional<detail::SmoothTopology> own_topology;
    const detail::SmoothTopology& t = detail::use_topology(mesh, topology, own_topology);
    detail::LocalContext ctx{mesh, t};
    const detail::Deadline deadline = detail::Deadline::in_seconds(opt.max_seconds);
    constexpr bool has_surface = !std::is_same_v<Surface, detail::NoSurface>;
    std::vector<detail::VertexMode> mode = detail::vertex_modes(mesh, t, opt.locked, has_surface && opt.move_boundary, opt.slide);

    std::vector<double> q;
    detail::all_hex_quality(mesh, q, opt.threads);
    std::vector<Index> bad;
    for (Index h = 0; h < mesh.num_hexes(); ++h)
        if (q[h] < opt.active_below) bad.push_back(h);
    std::vector<std::uint8_t> mark;
    std::vector<Index> active = detail::vertices_of_hexes(mesh, bad, mark);
    for (int k = 0; k < opt.active_rings; ++k) active = detail::dilate(mesh, t, active);
    {
        std::vector<Index> keep;
        for (Index v : active)
            if (mode[v] != detail::VertexMode::fixed) keep.push_back(v);
        active.swap(keep);
    }
    r.active_vertices = static_cast<Index>(active.size());
    std::vector<std::uint8_t> ever(mesh.points.size(), 0), refused(mesh.points.size(), 0);

    auto move = [&](Index v) -> bool {
        // the hexes at v, gathered once per visit (their samples computed only when a trial position is evaluated);
        // a boundary vertex's move comes from its boundary quads, so its hexes are gathered only when it moves far
        // enough (ctx.edge_length is star.edge_length: the same sums in the same order)
        thread_local detail::VertexStar star;
        const bool on_curve = mode[v] == detail::VertexMode::on_curve;  // slides along opt.slide's curve
        const bool bnd = mode[v] == detail::VertexMode::on_surface || on_curve;
        if (!bnd) star.gather_points(mesh, t, v);
        const Point x = mesh.points[v];
        const double L = bnd ? ctx.edge_length(v) : star.edge_length();
        if (!(L > 0)) return false;
        Vec3 d;
        Vec3 n = Vec3::Zero();
        if (bnd) {
            Point c = Point::Zero();
            double w = 0.0;
            for (Index k = t.v2q_offset[v]; k < t.v2q_offset[v + 1]; ++k) {
                const Quad& qd = mesh.boundary[t.v2q[k]].nodes;
                const Point& a = mesh.points[qd[0]];
                const Point& b = mesh.points[qd[1]];
                const Point& cc = mesh.points[qd[2]];
                const Point& e = mesh.points[qd[3]];
                const double area = 0.5 * (cc - a).cross(e - b).norm() + 1e-30;
                c += area * 0.25 * (a + b + cc + e);
                w += area;
            }
            if (!(w > 0)) return false;
            n = ctx.boundary_normal(v);
            if (n.squaredNorm() == 0) n = detail::surface_normal(surface, x);
            if (n.squaredNorm() == 0) return false;
            d = c / w - x;
            d -= d.dot(n) * n;
            if (on_curve) d = opt.slide->along(v, x, d);
        } else {
            Point c = Point::Zero();
            double w = 0.0;
            for (const detail::VertexStar::Item& it : star.items) {
                const auto& P = it.P;
                Point cen = Point::Zero();
                for (const Point& p : P) cen += p;
                cen *= 0.125;
                const Vec3 x1 = (P[1] - P[0]) + (P[2] - P[3]) + (P[5] - P[4]) + (P[6] - P[7]);
                const Vec3 x2 = (P[3] - P[0]) + (P[2] - P[1]) + (P[7] - P[4]) + (P[6] - P[5]);
                const Vec3 x3 = (P[4] - P[0]) + (P[5] - P[1]) + (P[6] - P[2]) + (P[7] - P[3]);
                const double vol = std::max(x1.dot(x2.cross(x3)) / 64.0, 1e-3 * L * L * L);
                c += vol * cen;
                w += vol;
            }
            d = c / w - x;
        }
        if (d.norm() < opt.min_move * L) return false;
        if (bnd) star.gather_points(mesh, t, v);
        // the hexes' current minima are q (kept up to date below): the same values as star.eval_plain(x)
        detail::HexMinima cur;
        for (Index k = t.v2h_offset[v]; k < t.v2h_offset[v + 1]; ++k) cur.add(q[t.v2h[k]]);
        const detail::LocalEval before = cur.plain(star.items.size());
        const bool check_dev = bnd && !on_curve && opt.max_deviation < std::numeric_limits<double>::infinity();
        // deviation(y) <= max(bound, deviation(x)); deviation(x) (closest-point queries) only when y exceeds the bound
        double dev_x = -1.0;
        auto within_deviation = [&](const Point& y) {
            const double d = ctx.surface_deviation(surface, v, y);
            if (d <= opt.max_deviation) return true;
            if (dev_x < 0) dev_x = ctx.surface_deviation(surface, v, x);
            return d <= dev_x;
        };
        double lam = opt.relaxation;
        for (int k = 0; k < 3; ++k, lam *= 0.5) {
            Point y = x + lam * d;
            if (on_curve) {
                const Point p = opt.slide->project(v, y);
                if ((p - y).norm() > 0.5 * L) continue;
                y = p;
            } else if (bnd) {
                const Point p = detail::surface_point(surface, y);
                if ((p - y).norm() > 0.5 * L) continue;
                y = p;
            }
            const detail::LocalEval e = star.eval_plain(y, before.min);  // stops once a hex falls below before.min
            if (e.min >= before.min && e.inverted <= before.inverted && (!opt.require_mean_gain || e.mean >= before.mean) &&
                (!check_dev || within_deviation(y))) {
                mesh.points[v] = y;
                // the hexes at v are shared by no other vertex of this colour, so no one else reads or writes them
                std::size_t i = 0;
                for (Index k = t.v2h_offset[v]; k < t.v2h_offset[v + 1]; ++k, ++i) q[t.v2h[k]] = star.items[i].last;
                return true;
            }
        }
        refused[v] = 1;
        return false;
    };

    for (int it = 0; it < opt.iterations; ++it) {
        if (deadline.passed()) {
            r.time_budget_hit = true;
            break;
        }
        std::vector<std::uint8_t> moved(mesh.points.size(), 0);
        std::fill(refused.begin(), refused.end(), 0);
        const Index n = detail::color_pass(t, active, opt.threads, moved, move);
        ++r.iterations;
        r.moves += n;
        for (Index v : active) {
            ever[v] |= moved[v];
            r.refused += refused[v];
        }
        if (n == 0) break;
        // next sweep: only vertices that moved or share a hex with one that moved
        std::vector<Index> mv;
        for (Index v : active)
            if (moved[v]) mv.push_back(v);
        std::vector<Index> near = detail::dilate(mesh, t, mv), next;
        std::vector<std::uint8_t> in(mesh.points.size(), 0);
        for (Index v : active) in[v] = 1;
        for (Index v : near)
            if (in[v]) next.push_back(v);
        active.swap(next);
    }
    for (std::uint8_t b : ever) r.vertices_moved += b;
    return r;
}

HEXGEN_NAMESPACE_END
