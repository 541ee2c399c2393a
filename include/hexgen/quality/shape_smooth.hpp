// hexgen/quality/shape_smooth.hpp
// shape_smooth: global smoothing of the interior vertices of a hex mesh towards cube-shaped corners.
//
// Input: a valid hex mesh (boundary quads present or computed), ShapeSmoothOptions. Output: the interior, unlocked
// vertices moved; the boundary vertices never move. Energy: the sum over every hex corner of the inverse mean ratio
//   eta(A) = |A|_F^2 / (3 det(A)^(2/3)),  A = [e1 e2 e3] the corner's three edge vectors (right-handed),
// which is 1 exactly for a cube corner (any scale), grows without bound as the corner flattens and is infinite for
// det <= 0, so no accepted step inverts a corner. Minimised by non-linear conjugate gradients (Polak-Ribiere+,
// backtracking Armijo line search) over all movable vertices at once.
//
// Why a global method: on a mesh made of affine copies of one cell (the RD tree's rhombohedra, scaled Jacobian
// 4/3^1.5 = 0.7698 at every corner) every vertex of a uniform region sits at a stationary point of any
// translation-invariant cell energy (it plays each corner role once), and at a kink of the min-based scaled
// Jacobian, so local vertex-by-vertex smoothers move it only where the region ends; the shape can improve only by
// deforming whole regions, which the conjugate-gradient steps do in a few hundred iterations.
//
// No guard here: the sum of eta trades a few corners for many, so the minimum scaled Jacobian may fall (measured on
// the RD sphere: mean 0.734 -> 0.798, minimum 0.359 -> 0.176 at coarse core hexes next to the lattice's valence-4
// and valence-12 vertices). The caller checks: the interior smoothing stage runs its max-min sweep and mean ascent
// after it and keeps the result only when the minimum did not fall (pipeline/stages/interior_smooth_stage.hpp).
// Deterministic for any thread count (per-hex work in parallel, sums and gathers in hex order).
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "../core/hex_mesh.hpp"
#include "../core/hex_topology.hpp"
#include "../core/parallel.hpp"

HEXGEN_NAMESPACE_BEGIN

struct ShapeSmoothOptions {
    /// Conjugate-gradient iterations at most. Default 200 (measured on the RD bunny, 136,952 hexes, followed by the
    /// interior max-min sweep and mean ascent: mean SJ 0.696 -> 0.740 with 100, 0.759 with 300).
    int max_iterations = 200;
    /// Stop when an iteration lowers the energy by less than this fraction of it. Default 1e-7.
    double relative_tolerance = 1e-7;
    int threads = 1;  ///< threads for the per-hex work. Default 1.
};

struct ShapeSmoothReport {
    int iterations = 0;         ///< conjugate-gradient iterations run
    double energy_before = 0;   ///< mean eta per corner on entry
    double energy_after = 0;    ///< ... on exit
    Index vertices_movable = 0; ///< interior, unlocked vertices
    bool moved = false;         ///< at least one step was taken (the points changed)
};

namespace detail {
/// eta of one hex (sum over its 8 corners) and, when grad != nullptr, its gradient per hex node.
/// Returns +inf when a corner has det <= 0.
inline double hex_shape_energy(const std::array<Point, 8>& P, std::array<Vec3, 8>* grad) {
    double e = 0;
    if (grad) grad->fill(Vec3::Zero());
    for (int c = 0; c < 8; ++c) {
        const auto& n = hex_topology::corner_neighbors[c];
        const Vec3 a = P[n[0]] - P[c], b = P[n[1]] - P[c], d = P[n[2]] - P[c];
        const Vec3 bxd = b.cross(d);
        const double det = a.dot(bxd);
        if (!(det > 0)) return std::numeric_limits<double>::infinity();
        const double f = a.squaredNorm() + b.squaredNorm() + d.squaredNorm();
        const double g = 3.0 * std::cbrt(det * det);
        const double eta = f / g;
        e += eta;
        if (grad) {
            const double s = 2.0 * eta / (3.0 * det);
            const Vec3 ga = (2.0 / g) * a - s * bxd;
            const Vec3 gb = (2.0 / g) * b - s * d.cross(a);
            const Vec3 gd = (2.0 / g) * d - s * a.cross(b);
            (*grad)[n[0]] += ga;
            (*grad)[n[1]] += gb;
            (*grad)[n[2]] += gd;
            (*grad)[c] -= ga + gb + gd;
        }
    }
    return e;
}
}  // namespace detail

/// Smooths the interior vertices of `mesh` (boundary quads computed when empty) towards cube corners; vertices
/// with locked[v] != 0 stay. See the header comment for the energy and why the caller must check the minimum.
inline ShapeSmoothReport shape_smooth(HexMesh& mesh, const ShapeSmoothOptions& opt = {},
                                      const std::vector<std::uint8_t>& locked = {}) {
    ShapeSmoothReport r;
    const std::size_t nh = mesh.hexes.size(), np = mesh.points.size();
    if (nh == 0) return r;
    if (mesh.boundary.empty()) compute_boundary(mesh);
    std::vector<std::uint8_t> movable(np, 1);
    for (const BoundaryQuad& q : mesh.boundary)
        for (Index v : q.nodes) movable[v] = 0;
    for (std::size_t v = 0; v < np && v < locked.size(); ++v)
        if (locked[v]) movable[v] = 0;
    // vertices no hex uses stay too
    std::vector<std::uint8_t> used(np, 0);
    for (const Hex& h : mesh.hexes)
        for (Index v : h) used[v] = 1;
    for (std::size_t v = 0; v < np; ++v) {
        movable[v] = movable[v] && used[v];
        r.vertices_movable += movable[v];
    }
    const int threads = std::max(1, opt.threads);
    if (r.vertices_movable == 0) return r;

    std::vector<double> he(nh);
    std::vector<std::array<Vec3, 8>> hg(nh);
    // energy (and gradient over the movable vertices) of positions X
    auto energy = [&](const std::vector<Point>& X, std::vector<Vec3>* G) {
        parallel_for(nh, threads, [&](std::size_t h) {
            std::array<Point, 8> P;
            for (int i = 0; i < 8; ++i) P[i] = X[mesh.hexes[h][i]];
            he[h] = detail::hex_shape_energy(P, G ? &hg[h] : nullptr);
        });
        double e = 0;
        for (double x : he) e += x;
        if (G && std::isfinite(e)) {
            std::fill(G->begin(), G->end(), Vec3::Zero());
            for (std::size_t h = 0; h < nh; ++h)
                for (int i = 0; i < 8; ++i) (*G)[mesh.hexes[h][i]] += hg[h][i];
            for (std::size_t v = 0; v < np; ++v)
                if (!movable[v]) (*G)[v] = Vec3::Zero();
        }
        return e;
    };
    std::vector<Point> X = mesh.points, Y(np);
    std::vector<Vec3> g(np), gprev(np), d(np, Vec3::Zero());
    double E = energy(X, &g);
    if (!std::isfinite(E)) return r;  // an inverted corner: nothing to do here
    r.energy_before = r.energy_after = E / (8.0 * static_cast<double>(nh));
    // initial step: a hundredth of the mean edge along the steepest direction's largest component
    double edge = 0;
    for (const Hex& h : mesh.hexes) edge += (mesh.points[h[1]] - mesh.points[h[0]]).norm();
    edge /= static_cast<double>(nh);
    double alpha = -1;
    auto dot = [&](const std::vector<Vec3>& u, const std::vector<Vec3>& w) {
        double s = 0;
        for (std::size_t v = 0; v < np; ++v) s += u[v].dot(w[v]);
        return s;
    };
    double gg = dot(g, g);
    for (std::size_t v = 0; v < np; ++v) d[v] = -g[v];
    for (int it = 0; it < opt.max_iterations && gg > 0; ++it) {
        double slope = dot(g, d);
        if (!(slope < 0)) {  // not a descent direction: restart along the gradient
            for (std::size_t v = 0; v < np; ++v) d[v] = -g[v];
            slope = -gg;
        }
        double dmax = 0;
        for (std::size_t v = 0; v < np; ++v) dmax = std::max(dmax, d[v].norm());
        if (!(dmax > 0)) break;
        if (alpha <= 0) alpha = 0.01 * edge / dmax;
        alpha = std::min(alpha * 2.0, 0.25 * edge / dmax);  // never more than a quarter edge in one step
        double En = std::numeric_limits<double>::infinity();
        bool ok = false;
        for (int k = 0; k < 40; ++k) {
            for (std::size_t v = 0; v < np; ++v) Y[v] = X[v] + alpha * d[v];
            En = energy(Y, nullptr);
            if (std::isfinite(En) && En <= E + 1e-4 * alpha * slope) {
                ok = true;
                break;
            }
            alpha *= 0.5;
        }
        if (!ok) break;
        X.swap(Y);
        gprev.swap(g);
        const double Eold = E;
        E = energy(X, &g);
        ++r.iterations;
        const double ggn = dot(g, g);
        // Polak-Ribiere+
        double num = 0;
        for (std::size_t v = 0; v < np; ++v) num += g[v].dot(g[v] - gprev[v]);
        const double beta = std::max(0.0, num / gg);
        gg = ggn;
        for (std::size_t v = 0; v < np; ++v) d[v] = -g[v] + beta * d[v];
        if (Eold - E < opt.relative_tolerance * Eold) break;
    }
    r.energy_after = E / (8.0 * static_cast<double>(nh));
    mesh.points = X;
    r.moved = r.iterations > 0;
    return r;
}

HEXGEN_NAMESPACE_END
