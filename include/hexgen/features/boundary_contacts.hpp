// hexgen/features/boundary_contacts.hpp
// Boundary self-contacts of a hex mesh, and a guard that undoes the moves that made new ones.
//
//   std::vector<BoundaryContact> boundary_contacts(const HexMesh& mesh, double relative_tolerance = 1e-6)
// Input: a hex mesh with mesh.boundary filled (compute_boundary). Output: every pair (boundary vertex p,
// boundary quad q) where p lies on q (within relative_tolerance x q's longest diagonal, measured to q's
// 4-triangle fan) without being one of q's corners: the hanging nodes and coincident vertices that
// validate_mesh counts (same test, conform/detail/validate_geometry.hpp), with the quad that each touches.
// Sorted by (vertex, quad). Used by the feature stages: a feature move that pulls the boundary onto itself
// (two sheets of a thin part onto one curve, a vertex onto a crease between two chain nodes) makes the mesh
// non-conforming although every hex keeps a positive Jacobian.
//
//   std::size_t undo_new_contacts(HexMesh& mesh, const std::vector<Point>& reference,
//                                 const std::vector<BoundaryContact>& allowed, int max_rounds = 16)
// Puts the vertices around every contact that is not in `allowed` (the vertex, the quad's corners and every
// vertex of the hexes around them) back to `reference` (the positions before the moves; same point ids,
// points beyond reference.size() are left), then the vertices of every hex that this left inverted (and
// that was not inverted at the reference), repeated until no new contact remains or max_rounds. Returns
// how many vertices were put back. The reference positions themselves have only the allowed contacts, so
// this ends with none new once every vertex near one is back.
#pragma once
#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include "../conform/detail/validate_geometry.hpp"
#include "../core/hex_mesh.hpp"
#include "../quality/scaled_jacobian.hpp"

HEXGEN_NAMESPACE_BEGIN

/// A boundary vertex lying on a boundary quad it is not a corner of (index into mesh.boundary).
struct BoundaryContact {
    Index vertex = invalid_index;
    Index quad = invalid_index;
    bool coincident = false;  ///< at one of the quad's corners (another index at the same position)
    friend bool operator<(const BoundaryContact& a, const BoundaryContact& b) {
        return a.vertex != b.vertex ? a.vertex < b.vertex : a.quad < b.quad;
    }
    friend bool operator==(const BoundaryContact& a, const BoundaryContact& b) {
        return a.vertex == b.vertex && a.quad == b.quad;
    }
};

inline std::vector<BoundaryContact> boundary_contacts(const HexMesh& mesh, double relative_tolerance = 1e-6) {
    std::vector<BoundaryContact> out;
    const std::size_t B = mesh.boundary.size();
    if (B == 0) return out;
    std::vector<std::uint32_t> bverts;
    bverts.reserve(B * 4);
    for (const BoundaryQuad& q : mesh.boundary)
        for (const Index v : q.nodes) bverts.push_back(static_cast<std::uint32_t>(v));
    std::sort(bverts.begin(), bverts.end());
    bverts.erase(std::unique(bverts.begin(), bverts.end()), bverts.end());
    double h = 0.0;
    for (const BoundaryQuad& bq : mesh.boundary) {
        const Quad& q = bq.nodes;
        h += std::max((mesh.points[q[2]] - mesh.points[q[0]]).norm(), (mesh.points[q[3]] - mesh.points[q[1]]).norm());
    }
    h /= static_cast<double>(B);
    detail::PointGrid grid;
    grid.build(mesh.points, bverts, h);
    for (std::size_t qi = 0; qi < B; ++qi) {
        const Quad& q = mesh.boundary[qi].nodes;
        const std::array<Point, 4> c{mesh.points[q[0]], mesh.points[q[1]], mesh.points[q[2]], mesh.points[q[3]]};
        const double diag = std::max((c[2] - c[0]).norm(), (c[3] - c[1]).norm());
        const double tol = relative_tolerance * diag, tol2 = tol * tol;
        Point lo = c[0], hi = c[0];
        for (int i = 1; i < 4; ++i) lo = lo.cwiseMin(c[i]), hi = hi.cwiseMax(c[i]);
        lo.array() -= tol;
        hi.array() += tol;
        grid.for_each_in_box(lo, hi, [&](std::uint32_t p) {
            const Index v = static_cast<Index>(p);
            if (v == q[0] || v == q[1] || v == q[2] || v == q[3]) return;
            const Point& x = mesh.points[v];
            if ((x.array() < lo.array()).any() || (x.array() > hi.array()).any()) return;
            if (detail::point_quad_distance_sq(x, c) > tol2) return;
            double corner = std::numeric_limits<double>::infinity();
            for (int i = 0; i < 4; ++i) corner = std::min(corner, (x - c[i]).squaredNorm());
            out.push_back({v, static_cast<Index>(qi), corner <= tol2});
        });
    }
    std::sort(out.begin(), out.end());
    return out;
}

inline std::size_t undo_new_contacts(HexMesh& mesh, const std::vector<Point>& reference,
                                     const std::vector<BoundaryContact>& allowed, int max_rounds = 16) {
    const Index np = mesh.num_points();
    std::vector<Index> vh_first(np + 1, 0), vh;
    for (const Hex& hx : mesh.hexes)
        for (const Index v : hx) ++vh_first[v + 1];
    for (Index v = 0; v < np; ++v) vh_first[v + 1] += vh_first[v];
    vh.resize(vh_first[np]);
    {
        std::vector<Index> fill(vh_first.begin(), vh_first.end() - 1);
        for (Index h = 0; h < mesh.num_hexes(); ++h)
            for (const Index v : mesh.hexes[h]) vh[fill[v]++] = h;
    }
    std::size_t restored = 0;
    auto put_back = [&](Index v) {
        for (Index j = vh_first[v]; j < vh_first[v + 1]; ++j)
            for (const Index w : mesh.hexes[vh[j]])
                if (static_cast<std::size_t>(w) < reference.size() && mesh.points[w] != reference[w])
                    mesh.points[w] = reference[w], ++restored;
    };
    auto sj_at_reference = [&](Index h) {
        std::array<Point, 8> c;
        for (int k = 0; k < 8; ++k) {
            const Index w = mesh.hexes[h][k];
            c[k] = static_cast<std::size_t>(w) < reference.size() ? reference[w] : mesh.points[w];
        }
        return scaled_jacobian(c);
    };
    for (int round = 0; round < max_rounds; ++round) {
        const std::vector<BoundaryContact> now = boundary_contacts(mesh);
        bool any = false;
        for (const BoundaryContact& c : now) {
            if (std::binary_search(allowed.begin(), allowed.end(), c)) continue;
            any = true;
            put_back(c.vertex);
            for (const Index w : mesh.boundary[static_cast<std::size_t>(c.quad)].nodes) put_back(w);
        }
        if (!any) break;
        // a partial put-back may fold a hex between put-back and moved vertices: put those back too
        for (int k = 0; k < 64; ++k) {
            bool folded = false;
            for (Index h = 0; h < mesh.num_hexes(); ++h) {
                if (scaled_jacobian(mesh.corners(h)) > 0 || !(sj_at_reference(h) > 0)) continue;
                for (const Index w : mesh.hexes[h])
                    if (static_cast<std::size_t>(w) < reference.size() && mesh.points[w] != reference[w])
                        mesh.points[w] = reference[w], ++restored, folded = true;
            }
            if (!folded) break;
        }
    }
    return restored;
}

HEXGEN_NAMESPACE_END
