// hexgen/features/undo_contacts.hpp
// A guard of the feature stages: the moves that made the boundary touch itself are undone.
//
// A feature move that pulls the boundary onto itself (two sheets of a thin part onto one curve, a vertex onto
// a crease between two chain nodes) makes the mesh non-conforming (hanging nodes / coincident vertices in
// validate_mesh) although every hex keeps a positive Jacobian. Contacts are found by boundary_contacts
// (boundary/boundary_contacts.hpp) at validate_mesh's tolerance (1e-6 x the quad diagonal).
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

#include "../boundary/boundary_contacts.hpp"
#include "../boundary/detail/hex_adjacency.hpp"
#include "../core/hex_mesh.hpp"
#include "../quality/scaled_jacobian.hpp"

HEXGEN_NAMESPACE_BEGIN

/// validate_mesh's "lies on a quad" tolerance, relative to the quad's longest diagonal.
inline constexpr double contact_tolerance = 1e-6;

inline std::size_t undo_new_contacts(HexMesh& mesh, const std::vector<Point>& reference,
                                     const std::vector<BoundaryContact>& allowed, int max_rounds = 16) {
    const detail::VertexHexes vh = detail::vertex_hexes(mesh);
    std::size_t restored = 0;
    auto put_back = [&](Index v) {
        for (const Index h : vh.of(v))
            for (const Index w : mesh.hexes[h])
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
        const std::vector<BoundaryContact> now = boundary_contacts(mesh, contact_tolerance);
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
