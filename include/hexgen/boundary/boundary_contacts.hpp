// hexgen/boundary/boundary_contacts.hpp
// Boundary self-contacts of a hex mesh and their repair.
//
// After projection, smoothing and snapping, two sheets of the mesh boundary can touch where the input is
// thinner than the cells can follow (a sliver, both sides of a thin plate projected onto the same spot,
// two staircase layers of the core projected onto one concave crease): a boundary vertex then lies on a
// boundary quad it is not a corner of, which validate_mesh counts as a hanging node or a coincident vertex
// (the mesh is no longer conforming there). Each move was accepted by a check local to the moved vertex's
// hexes, which cannot see the other sheet; this header compares against the whole boundary.
//
//   boundary_contacts(mesh, relative_gap, threads)
//       every (boundary vertex v, boundary quad q) with v not a corner of q and the distance from v to q
//       (the quad as 4 triangles fanned around its centre, as validate_mesh measures it) at most
//       relative_gap x q's longest diagonal; sorted by (v, q). relative_gap >= validate_mesh's tolerance
//       (1e-6) finds every contact the validation would report, and a larger gap leaves a margin.
//   separate_boundary_contacts(mesh, previous, options)
//       moves the contact vertices off the other sheet, in rounds: first back to `previous[v]` (the
//       position before the step that made the contact, when given and different), else towards the
//       vertex's interior edge neighbours (into its own hexes, away from the sheet it touches) by growing
//       fractions; a move is accepted when every hex at the vertex keeps a scaled Jacobian above
//       min(its worst value before, min_scaled_jacobian), stays non-degenerate, and the vertex clears every
//       quad it touched. Returns what it did; contacts_after > 0 when some could not be separated.
#pragma once
#include <algorithm>
#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "../conform/detail/validate_geometry.hpp"
#include "../core/hex_mesh.hpp"
#include "../core/parallel.hpp"
#include "../quality/scaled_jacobian.hpp"
#include "detail/hex_adjacency.hpp"

HEXGEN_NAMESPACE_BEGIN

struct BoundaryContact {
    Index vertex = invalid_index;  ///< boundary vertex lying on (or within the gap of) ...
    Index quad = invalid_index;    ///< ... this boundary quad (index into mesh.boundary), not one of its corners
    friend bool operator<(const BoundaryContact& a, const BoundaryContact& b) {
        return a.vertex < b.vertex || (a.vertex == b.vertex && a.quad < b.quad);
    }
    friend bool operator==(const BoundaryContact& a, const BoundaryContact& b) { return a.vertex == b.vertex && a.quad == b.quad; }
};

/// Every boundary vertex within relative_gap x the quad diagonal of a boundary quad it is not a corner of
/// (see the header comment). mesh.boundary must be set (compute_boundary).
inline std::vector<BoundaryContact> boundary_contacts(const HexMesh& mesh, double relative_gap = 1e-4, int threads = 1) {
    std::vector<BoundaryContact> out;
    const std::size_t B = mesh.boundary.size();
    if (B == 0) return out;
    std::vector<std::uint32_t> bverts;
    {
        std::vector<std::uint8_t> on(mesh.points.size(), 0);
        for (const auto& q : mesh.boundary)
            for (Index v : q.nodes)
                if (!on[v]) on[v] = 1, bverts.push_back(static_cast<std::uint32_t>(v));
        std::sort(bverts.begin(), bverts.end());
    }
    double h = 0.0;
    for (const auto& bq : mesh.boundary) {
        const Quad& q = bq.nodes;
        h += std::max((mesh.points[q[2]] - mesh.points[q[0]]).norm(), (mesh.points[q[3]] - mesh.points[q[1]]).norm());
    }
    h /= static_cast<double>(B);
    detail::PointGrid grid;
    grid.build(mesh.points, bverts, h);
    const std::size_t chunk = 1024, chunks = (B + chunk - 1) / chunk;
    std::vector<std::vector<BoundaryContact>> found(chunks);
    parallel_for(chunks, threads, [&](std::size_t ch) {
        for (std::size_t qi = ch * chunk, hi = std::min(B, qi + chunk); qi < hi; ++qi) {
            const Quad& q = mesh.boundary[qi].nodes;
            const std::array<Point, 4> c{mesh.points[q[0]], mesh.points[q[1]], mesh.points[q[2]], mesh.points[q[3]]};
            const double tol = relative_gap * std::max((c[2] - c[0]).norm(), (c[3] - c[1]).norm());
            Point lo = c[0], up = c[0];
            for (int i = 1; i < 4; ++i) lo = lo.cwiseMin(c[i]), up = up.cwiseMax(c[i]);
            lo.array() -= tol;
            up.array() += tol;
            grid.for_each_in_box(lo, up, [&](std::uint32_t p) {
                const Index v = static_cast<Index>(p);
                if (v == q[0] || v == q[1] || v == q[2] || v == q[3]) return;
                const Point& x = mesh.points[v];
                if ((x.array() < lo.array()).any() || (x.array() > up.array()).any()) return;
                if (detail::point_quad_distance_sq(x, c) <= tol * tol) found[ch].push_back({v, static_cast<Index>(qi)});
            });
        }
    }, 1);
    for (auto& f : found) out.insert(out.end(), f.begin(), f.end());
    std::sort(out.begin(), out.end());
    return out;
}

struct SeparateContactsOptions {
    /// A vertex is in contact when it lies within this x the quad's longest diagonal of a boundary quad it is
    /// not a corner of (validate_mesh reports 1e-6). Default 1e-4.
    double relative_gap = 1e-4;
    /// A separated vertex must clear the quads it touched by this x their longest diagonal (> relative_gap,
    /// so that it is not found again next round). Default 1e-3.
    double relative_clearance = 1e-3;
    /// Hexes at a moved vertex must keep a scaled Jacobian above min(their worst before, this). Default 0.05.
    double min_scaled_jacobian = 0.05;
    int rounds = 8;   ///< rounds of detection and moves. Default 8.
    int threads = 1;  ///< threads for the contact search. Default 1.
};

struct SeparateContactsReport {
    Index contacts_before = 0;  ///< contact vertices on entry
    Index reverted = 0;         ///< moves back to the previous position
    Index pushed = 0;           ///< moves into the vertex's own hexes
    Index contacts_after = 0;   ///< contact vertices left (0: no hanging node from a boundary contact)
};

/// Separates touching boundary sheets (see the header comment). `previous`, when not null, holds a position
/// per mesh point from before the step that may have made the contacts (size mesh.points.size()).
inline SeparateContactsReport separate_boundary_contacts(HexMesh& mesh, const std::vector<Point>* previous = nullptr,
                                                         const SeparateContactsOptions& opt = {}) {
    SeparateContactsReport r;
    if (mesh.hexes.empty()) return r;
    if (mesh.boundary.empty()) compute_boundary(mesh);
    if (previous && previous->size() != mesh.points.size()) previous = nullptr;
    // the adjacency is built when the first contact is found (most meshes have none)
    detail::VertexHexes vh;
    std::vector<std::uint8_t> on_boundary;
    auto build_adjacency = [&] {
        if (!on_boundary.empty()) return;
        vh = detail::vertex_hexes(mesh, opt.threads);
        on_boundary.assign(mesh.points.size(), 0);
        for (const auto& q : mesh.boundary)
            for (Index v : q.nodes) on_boundary[v] = 1;
    };
    auto worst_around = [&](Index v) { return detail::worst_scaled_jacobian_around(mesh, vh, v); };
    // where "into its own hexes" is: the mean of the interior edge neighbours, else the mean hex centre
    auto inward_point = [&](Index v) {
        Point s = Point::Zero();
        int n = 0;
        for (Index h : vh.of(v)) {
            const Hex& H = mesh.hexes[h];
            const int k = static_cast<int>(std::find(H.begin(), H.end(), v) - H.begin());
            for (const auto& e : detail::hex_edge_corners)
                for (int s2 = 0; s2 < 2; ++s2)
                    if (e[s2] == k && !on_boundary[H[e[1 - s2]]]) s += mesh.points[H[e[1 - s2]]], ++n;
        }
        if (n > 0) return Point(s / n);
        for (Index h : vh.of(v)) {
            Point c = Point::Zero();
            for (Index w : mesh.hexes[h]) c += mesh.points[w];
            s += c / 8.0;
            ++n;
        }
        return n > 0 ? Point(s / n) : mesh.points[v];
    };
    auto clears = [&](const Point& x, const std::vector<Index>& quads) {
        for (Index qi : quads) {
            const Quad& q = mesh.boundary[qi].nodes;
            const std::array<Point, 4> c{mesh.points[q[0]], mesh.points[q[1]], mesh.points[q[2]], mesh.points[q[3]]};
            const double tol = opt.relative_clearance * std::max((c[2] - c[0]).norm(), (c[3] - c[1]).norm());
            if (detail::point_quad_distance_sq(x, c) <= tol * tol) return false;
        }
        return true;
    };
    std::vector<Index> quads;
    for (int round = 0; round < std::max(1, opt.rounds); ++round) {
        const std::vector<BoundaryContact> cs = boundary_contacts(mesh, opt.relative_gap, opt.threads);
        Index vertices = 0;
        for (std::size_t i = 0; i < cs.size(); ++i) vertices += i == 0 || cs[i].vertex != cs[i - 1].vertex;
        if (round == 0) r.contacts_before = vertices;
        r.contacts_after = vertices;
        if (cs.empty()) break;
        build_adjacency();
        bool any = false;
        for (std::size_t i = 0; i < cs.size();) {
            const Index v = cs[i].vertex;
            quads.clear();
            for (; i < cs.size() && cs[i].vertex == v; ++i) quads.push_back(cs[i].quad);
            const Point p = mesh.points[v];
            const double need = std::min(worst_around(v), opt.min_scaled_jacobian);
            auto accept = [&](const Point& x) {
                mesh.points[v] = x;
                if (clears(x, quads) && worst_around(v) > need) return true;
                mesh.points[v] = p;
                return false;
            };
            if (previous && (*previous)[v] != p && accept((*previous)[v])) {
                ++r.reverted;
                any = true;
                continue;
            }
            const Point in = inward_point(v);
            for (double f : {0.02, 0.05, 0.1, 0.2, 0.35, 0.5})
                if (accept(Point(p + f * (in - p)))) {
                    ++r.pushed;
                    any = true;
                    break;
                }
        }
        if (!any) break;
    }
    if (r.contacts_after > 0) {  // count what is left after the last round's moves
        const std::vector<BoundaryContact> cs = boundary_contacts(mesh, opt.relative_gap, opt.threads);
        r.contacts_after = 0;
        for (std::size_t i = 0; i < cs.size(); ++i) r.contacts_after += i == 0 || cs[i].vertex != cs[i - 1].vertex;
    }
    return r;
}

HEXGEN_NAMESPACE_END
