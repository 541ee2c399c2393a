// hexgen/quality/patch_optimize.hpp
// Joint optimisation of the worst hexes: all movable corners of a bad hex move together, by ascent of the
// soft minimum of the scaled-Jacobian samples of every hex around them (the "patch").
//
//   template <class Surface>
//   PatchOptimizeReport optimize_patches(HexMesh& mesh, const Surface& surface, const PatchOptimizeOptions& = {});
//
// Why: the per-vertex optimiser (optimize.hpp) stops where raising the worst hex needs two or more of its
// corners to move at once (each one alone would lower a neighbour). Here the up-to-24 coordinates of the
// hex's corners are one ascent variable: numerical gradient of the soft minimum (log-sum-exp, `temperature`,
// samples above `clip` count as clip) over the patch, boundary corners in their tangent planes and
// re-projected onto the surface (or, with max_offset > 0 in patches below offset_below, in 3D within a bounded
// distance of it), backtracking line search; a step is taken only when the true minimum of
// the patch rises and no patch hex inverts (so the mesh minimum never falls) and the boundary stays within
// max_deviation of the surface.
// Worklist: each pass takes the hexes below min(threshold, floor + band), worst first (ties by index), at
// most max_hexes_per_pass of them, and optimises each one's patch in turn (in rounds of patches that share
// no hex, run in parallel: the same result as the serial loop, on any thread count). A hex whose patch minimum did not rise by min_gain is "stuck" and left
// out (of the worklist and of the floor, the minimum over the hexes not stuck) until one of its corners moves
// in another patch, so the passes work up the quality band past hexes that cannot improve. Stops when no
// hex is left below the band, or after max_passes.
// Input: a hex mesh (mesh.boundary computed when empty) and a surface projector (`closest_point(p).point`).
// Output: mesh.points changed in place.
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <type_traits>
#include <vector>

#include "detail/smooth_common.hpp"

HEXGEN_NAMESPACE_BEGIN

struct PatchOptimizeOptions {
    double threshold = 0.6;           ///< only hexes below this are optimised
    double band = 0.05;               ///< a pass takes the hexes below min(threshold, mesh minimum + band)
    int max_passes = 6;               ///< passes over the worklist (iteration budget)
    int max_hexes_per_pass = 400;     ///< worst hexes optimised per pass (work bound)
    int steps = 8;                    ///< ascent steps per patch
    int line_search = 6;              ///< step halvings per ascent step
    double initial_step = 0.1;        ///< first trial step (largest corner move), times the hex's mean edge length
    double temperature = 60.0;        ///< soft-min sharpness
    double clip = 0.8;                ///< samples above this count as this in the soft minimum
    double min_gain = 1e-3;           ///< a patch whose minimum rises by less is stuck (see the header comment)
    double max_projection_jump = 0.5; ///< boundary corner: reject when re-projection moves it more (x edge length)
    bool move_boundary = true;        ///< false: boundary vertices stay where they are
    bool star = false;                ///< true: a hex's patch also takes the movable vertices of every hex around
                                      ///< its worst corner (the corner's whole star moves with it: where the
                                      ///< hex's own corners are stuck because a neighbour of the corner holds them)
    double max_offset = 0.0;          ///< > 0: boundary corners move in 3D and may leave the surface by at most
                                      ///< this x edge length (and never farther than max_deviation); 0: on it
    double offset_below = 0.3;        ///< ... only in patches whose minimum is below this (the pipeline's snap
                                      ///< stage may pull vertices back onto the surface down to 0.3, so moves
                                      ///< off it above that would be partly undone)
    double max_deviation = std::numeric_limits<double>::infinity();  ///< boundary moves may not take the local
                                      ///< surface deviation (quad centres / edge midpoints to surface) above this
    int threads = 0;                  ///< for the quality evaluation only; results do not depend on it
    double max_seconds = 0.0;         ///< safety-net time budget (<= 0: none)
    std::vector<std::uint8_t> locked; ///< per vertex, 1 = never move
    const CurveSlide* slide = nullptr; ///< locked vertices it lists slide along their curve (curve_slide.hpp). Default none.
};

struct PatchOptimizeReport {
    Index patches = 0;             ///< patches optimised (hex visits)
    Index improved = 0;            ///< patches whose minimum rose
    Index vertices_moved = 0;      ///< distinct vertices moved
    int passes = 0;                ///< passes run
    bool time_budget_hit = false;  ///< stopped by max_seconds
};

namespace detail {

/// The patch of a hex: its movable corners and every hex incident to one of them.
struct HexPatch {
    std::vector<Index> verts;  ///< movable corners
    std::vector<Index> hexes;  ///< hexes touching a movable corner (sorted, unique)
};

/// Soft minimum, true minimum and inverted count of the samples of the listed hexes at the mesh's points.
struct PatchEval {
    double soft = -std::numeric_limits<double>::infinity();
    double min = -1.0;
    int inverted = 0;
};
inline PatchEval eval_patch(const HexMesh& m, const std::vector<Index>& hexes, double T, double clip) {
    SoftMin soft{T, clip};
    double truemin = std::numeric_limits<double>::infinity();
    int inv = 0;
    for (Index h : hexes) {
        const double q = hex_min_quality(m.corners(h), [&](double x) { soft.add(x); });
        truemin = std::min(truemin, q);
        inv += q <= 0.0;
    }
    PatchEval e;
    if (soft.empty()) return e;
    e.soft = soft.value();
    e.min = truemin;
    e.inverted = inv;
    return e;
}

/// eval_patch in two phases for the line search: min and inverted count first (the samples kept in `buf`), the soft
/// minimum only when want(min, inverted) holds (`soft_done`), from the stored samples in eval_patch's order, so the
/// same bits as eval_patch. A rejected trial skips the exponentials.
template <class Want>
inline PatchEval eval_patch_if(const HexMesh& m, const std::vector<Index>& hexes, double T, double clip, Want&& want,
                               std::vector<double>& buf, bool& soft_done) {
    buf.resize(9 * hexes.size());
    double truemin = std::numeric_limits<double>::infinity();
    int inv = 0;
    for (std::size_t k = 0; k < hexes.size(); ++k) {
        double* out = buf.data() + 9 * k;
        const double q = hex_min_quality(m.corners(hexes[k]), [&](double x) { *out++ = x; });
        truemin = std::min(truemin, q);
        inv += q <= 0.0;
    }
    PatchEval e;
    soft_done = true;
    if (hexes.empty()) return e;  // eval_patch: no samples, the default
    e.min = truemin;
    e.inverted = inv;
    if (!want(e.min, e.inverted)) {
        soft_done = false;
        return e;
    }
    SoftMin soft{T, clip};
    for (double x : buf) soft.add(x);
    e.soft = soft.value();
    return e;
}

}  // namespace detail

template <class Surface>
PatchOptimizeReport optimize_patches(HexMesh& mesh, const Surface& surface, const PatchOptimizeOptions& opt = {},
                                     const detail::SmoothTopology* topology = nullptr) {
    PatchOptimizeReport r;
    detail::ensure_boundary(mesh);
    if (mesh.hexes.empty()) return r;
    std::optional<detail::SmoothTopology> own_topology;
    const detail::SmoothTopology& t = detail::use_topology(mesh, topology, own_topology);
    detail::LocalContext ctx{mesh, t};
    const detail::Deadline deadline = detail::Deadline::in_seconds(opt.max_seconds);
    constexpr bool has_surface = !std::is_same_v<Surface, detail::NoSurface>;
    const std::vector<detail::VertexMode> mode =
        detail::vertex_modes(mesh, t, opt.locked, has_surface && opt.move_boundary, opt.slide);
    const bool check_dev = opt.max_deviation < std::numeric_limits<double>::infinity();

    std::vector<double> q;
    detail::all_hex_quality(mesh, q, opt.threads);
    std::vector<std::uint8_t> ever(mesh.points.size(), 0);
    // stuck: a patch that did not rise; skipped until a vertex of the hex moves (in another patch)
    std::vector<std::uint8_t> stuck(mesh.hexes.size(), 0);

    // the patch of a hex (depends on the topology and the vertex modes only)
    auto patch_of = [&](Index h0) {
        detail::HexPatch p;
        for (Index v : mesh.hexes[h0])
            if (mode[v] != detail::VertexMode::fixed && std::find(p.verts.begin(), p.verts.end(), v) == p.verts.end())
                p.verts.push_back(v);
        if (opt.star) {  // the star of the worst corner: every movable vertex of the hexes around it
            const auto P = mesh.corners(h0);
            int worst = 0;
            double wq = std::numeric_limits<double>::infinity();
            for (int c = 0; c < 8; ++c) {
                const double sc = detail::VertexStar::corner_sample(P, c);
                if (sc < wq) {
                    wq = sc;
                    worst = c;
                }
            }
            const Index w = mesh.hexes[h0][worst];
            for (Index k = t.v2h_offset[w]; k < t.v2h_offset[w + 1]; ++k)
                for (Index v : mesh.hexes[t.v2h[k]])
                    if (mode[v] != detail::VertexMode::fixed && std::find(p.verts.begin(), p.verts.end(), v) == p.verts.end())
                        p.verts.push_back(v);
        }
        for (Index v : p.verts)
            for (Index k = t.v2h_offset[v]; k < t.v2h_offset[v + 1]; ++k) p.hexes.push_back(t.v2h[k]);
        std::sort(p.hexes.begin(), p.hexes.end());
        p.hexes.erase(std::unique(p.hexes.begin(), p.hexes.end()), p.hexes.end());
        return p;
    };

    // one patch: returns true when its minimum rose. Reads the points of p.hexes only, writes the points of
    // p.verts and q / stuck of p.hexes only (so patches with disjoint hex sets may run at the same time).
    auto optimise = [&](Index h0, const detail::HexPatch& p) {
        if (p.verts.empty()) return false;
        const std::size_t n = p.verts.size();
        double L = 0.0;
        for (const auto& e : hex_topology::edges) L += (mesh.points[mesh.hexes[h0][e[0]]] - mesh.points[mesh.hexes[h0][e[1]]]).norm();
        L /= 12.0;
        if (!(L > 0)) return false;
        // per boundary corner: its deviation bound (never below what it has now) and tangent normal
        std::vector<double> dev_bound(n, opt.max_deviation);
        std::vector<Vec3> normal(n, Vec3::Zero());
        std::vector<std::uint8_t> frozen(n, 0);
        for (std::size_t i = 0; i < n; ++i) {
            const Index v = p.verts[i];
            if (mode[v] != detail::VertexMode::on_surface) continue;
            if (check_dev) dev_bound[i] = std::max(opt.max_deviation, ctx.surface_deviation(surface, v, mesh.points[v]));
            normal[i] = ctx.boundary_normal(v);
            if (normal[i].squaredNorm() == 0) normal[i] = detail::surface_normal(surface, mesh.points[v]);
            if (normal[i].squaredNorm() == 0) frozen[i] = 1;
        }
        std::vector<Point> x(n);
        for (std::size_t i = 0; i < n; ++i) x[i] = mesh.points[p.verts[i]];
        const std::vector<Point> start = x;
        detail::PatchEval cur = detail::eval_patch(mesh, p.hexes, opt.temperature, opt.clip);
        const double start_min = cur.min;
        if (cur.min >= opt.clip) return false;
        const bool off_surface = opt.max_offset > 0 && cur.min < opt.offset_below;
        const double hstep = 1e-4 * L;
        double step = opt.initial_step * L;
        std::vector<Vec3> g(n);
        // per movable corner: the patch hexes containing it (position in p.hexes, ascending) and its corner there
        std::vector<std::array<double, 9>> samples(p.hexes.size());
        std::vector<std::pair<std::size_t, int>> incident;
        std::vector<std::size_t> incident_offset(n + 1, 0);
        for (std::size_t i = 0; i < n; ++i) {
            for (std::size_t k = 0; k < p.hexes.size(); ++k) {
                const Hex& hx = mesh.hexes[p.hexes[k]];
                for (int c = 0; c < 8; ++c)
                    if (hx[c] == p.verts[i]) incident.emplace_back(k, c);
            }
            incident_offset[i + 1] = incident.size();
        }
        for (int it = 0; it < opt.steps; ++it) {
            // forward-difference gradient of the soft minimum, per corner coordinate. The samples of the patch
            // at x are computed once; a trial move of one corner recomputes only the five samples of each of its
            // hexes that involve it, and the soft minimum takes all samples in the same order as eval_patch
            // (so the gradient is bit-identical to evaluating the whole patch).
            for (std::size_t k = 0; k < p.hexes.size(); ++k) {
                const auto P = mesh.corners(p.hexes[k]);
                for (int c = 0; c < 8; ++c) samples[k][c] = detail::VertexStar::corner_sample(P, c);
                samples[k][8] = detail::VertexStar::centre_sample(P);
            }
            double gmax = 0.0;
            for (std::size_t i = 0; i < n; ++i) {
                g[i] = Vec3::Zero();
                if (frozen[i]) continue;
                Point& pv = mesh.points[p.verts[i]];
                for (int d = 0; d < 3; ++d) {
                    const double keep = pv[d];
                    pv[d] = keep + hstep;
                    detail::SoftMin soft{opt.temperature, opt.clip};
                    std::size_t j = incident_offset[i];
                    for (std::size_t k = 0; k < p.hexes.size(); ++k) {
                        if (j < incident_offset[i + 1] && incident[j].first == k) {
                            const auto P = mesh.corners(p.hexes[k]);
                            const int at = incident[j].second;
                            std::array<double, 9> sk = samples[k];
                            sk[at] = detail::VertexStar::corner_sample(P, at);
                            for (int e : hex_topology::corner_neighbors[at]) sk[e] = detail::VertexStar::corner_sample(P, e);
                            sk[8] = detail::VertexStar::centre_sample(P);
                            for (double x : sk) soft.add(x);
                            ++j;
                        } else {
                            for (double x : samples[k]) soft.add(x);
                        }
                    }
                    g[i][d] = (soft.value() - cur.soft) / hstep;
                    pv[d] = keep;
                }
                if (mode[p.verts[i]] == detail::VertexMode::on_surface && !off_surface) g[i] -= g[i].dot(normal[i]) * normal[i];
                if (mode[p.verts[i]] == detail::VertexMode::on_curve) g[i] = opt.slide->along(p.verts[i], x[i], g[i]);
                gmax = std::max(gmax, g[i].norm());
            }
            if (!(gmax > 1e-12)) break;
            bool accepted = false;
            double a = step;
            for (int ls = 0; ls < opt.line_search && !accepted; ++ls, a *= 0.5) {
                // a corner whose trial position is not admissible stays where it is (the others still move)
                bool any = false;
                for (std::size_t i = 0; i < n; ++i) {
                    if (frozen[i] || g[i].squaredNorm() == 0) continue;
                    Point y = x[i] + (a / gmax) * g[i];
                    bool admissible = true;
                    if (mode[p.verts[i]] == detail::VertexMode::on_curve) {  // back onto its curve, never off it
                        const Point yp = opt.slide->project(p.verts[i], y);
                        if ((yp - y).norm() > opt.max_projection_jump * L) admissible = false;
                        y = yp;
                    } else if (mode[p.verts[i]] == detail::VertexMode::on_surface) {
                        const Point yp = detail::surface_point(surface, y);
                        if (off_surface) {  // off the surface, bounded
                            const double d = (yp - y).norm();
                            if (d > opt.max_offset * L || (check_dev && d > dev_bound[i])) admissible = false;
                        } else {
                            if ((yp - y).norm() > opt.max_projection_jump * L) admissible = false;
                            y = yp;
                        }
                    }
                    if (admissible) {
                        mesh.points[p.verts[i]] = y;
                        any = true;
                    }
                }
                if (any) {
                    // the acceptance needs only min and inverted: the soft minimum (for the next gradient) only then
                    thread_local std::vector<double> sample_buf;
                    bool soft_done = true;
                    const detail::PatchEval e = detail::eval_patch_if(mesh, p.hexes, opt.temperature, opt.clip, [&](double mn, int inv) {
                        return inv <= cur.inverted && mn > cur.min + 1e-9;
                    }, sample_buf, soft_done);
                    bool ok = soft_done && e.inverted <= cur.inverted && e.min > cur.min + 1e-9;
                    for (std::size_t i = 0; i < n && ok && check_dev; ++i)
                        if (mode[p.verts[i]] == detail::VertexMode::on_surface &&
                            ctx.surface_deviation(surface, p.verts[i], mesh.points[p.verts[i]]) > dev_bound[i])
                            ok = false;
                    if (ok) {
                        for (std::size_t i = 0; i < n; ++i) x[i] = mesh.points[p.verts[i]];
                        cur = e;
                        accepted = true;
                        step = std::min(2.0 * a, opt.initial_step * L);
                    }
                }
                if (!accepted)
                    for (std::size_t i = 0; i < n; ++i) mesh.points[p.verts[i]] = x[i];
            }
            if (!accepted || cur.min >= opt.clip) break;
            for (std::size_t i = 0; i < n; ++i)
                if (mode[p.verts[i]] == detail::VertexMode::on_surface && !frozen[i]) {
                    const Vec3 nn = ctx.boundary_normal(p.verts[i]);
                    if (nn.squaredNorm() > 0) normal[i] = nn;
                }
        }
        for (std::size_t i = 0; i < n; ++i) mesh.points[p.verts[i]] = x[i];
        bool moved = false;
        for (std::size_t i = 0; i < n; ++i) {
            const bool mv = x[i] != start[i];
            ever[p.verts[i]] |= mv;
            moved |= mv;
        }
        for (Index h : p.hexes) {
            q[h] = detail::hex_min_quality(mesh.corners(h));
            if (moved) stuck[h] = 0;
        }
        return cur.min > start_min + opt.min_gain;
    };

    std::vector<std::uint32_t> claim(mesh.hexes.size(), 0);  // round stamp of the last claim of a hex
    std::uint32_t stamp = 0;
    for (int pass = 0; pass < opt.max_passes; ++pass) {
        if (deadline.passed()) {
            r.time_budget_hit = true;
            break;
        }
        double floor = std::numeric_limits<double>::infinity();
        for (Index h = 0; h < mesh.num_hexes(); ++h)
            if (!stuck[h]) floor = std::min(floor, q[h]);
        const double below = std::min(opt.threshold, floor + opt.band);
        std::vector<Index> work;
        for (Index h = 0; h < mesh.num_hexes(); ++h)
            if (q[h] < below && !stuck[h]) work.push_back(h);
        if (work.empty()) break;
        std::sort(work.begin(), work.end(), [&](Index a, Index b) { return q[a] < q[b] || (q[a] == q[b] && a < b); });
        if (static_cast<int>(work.size()) > opt.max_hexes_per_pass) work.resize(static_cast<std::size_t>(std::max(0, opt.max_hexes_per_pass)));
        // The worklist is processed in rounds: a round takes, in worklist order, every patch whose hexes
        // (and its own hex) meet no hex of a patch taken or passed over earlier in the round, and runs them in
        // parallel. Patches that share no hex do not see each other's moves, and two patches that share one run
        // in worklist order, so the result is that of the serial worst-first loop, on any thread count.
        std::vector<detail::HexPatch> patches(work.size());
        parallel_for_dynamic(work.size(), opt.threads, [&](std::size_t i) {
            patches[i] = patch_of(work[i]);
            patches[i].hexes.push_back(work[i]);  // its own hex (q / stuck of it are read and written)
        }, 16);
        std::vector<std::uint8_t> done(work.size(), 0);
        std::vector<std::size_t> batch;
        std::vector<std::uint8_t> rose;
        Index improved = 0;
        for (;;) {
            ++stamp;
            batch.clear();
            for (std::size_t i = 0; i < work.size(); ++i) {
                if (done[i]) continue;
                const std::vector<Index>& hs = patches[i].hexes;
                bool blocked = false;
                for (Index h : hs) blocked |= claim[h] == stamp;
                if (!blocked) {
                    const Index h = work[i];
                    if (q[h] >= below || stuck[h]) {  // raised (or tried) by an earlier patch of this pass
                        done[i] = 1;
                        continue;
                    }
                    batch.push_back(i);
                    done[i] = 1;
                }
                for (Index h : hs) claim[h] = stamp;  // later patches sharing a hex wait for this one
            }
            if (batch.empty()) break;
            rose.assign(batch.size(), 0);
            parallel_for_dynamic(batch.size(), opt.threads, [&](std::size_t k) {
                const std::size_t i = batch[k];
                patches[i].hexes.pop_back();  // optimise over the patch proper
                rose[k] = optimise(work[i], patches[i]) ? 1 : 0;
                patches[i].hexes.push_back(work[i]);
            }, 1);
            for (std::size_t k = 0; k < batch.size(); ++k) {
                ++r.patches;
                if (!rose[k]) stuck[work[batch[k]]] = 1;
                improved += rose[k];
            }
        }
        r.improved += improved;
        ++r.passes;  // hexes that did not rise are stuck now: the next pass's floor and band move up past them
    }
    for (std::uint8_t b : ever) r.vertices_moved += b;
    return r;
}

HEXGEN_NAMESPACE_END
