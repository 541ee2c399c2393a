// hexgen/conform/validate.hpp
// Validity of a hex mesh: conformity, boundary topology, volumes and element validity.
//
//   validate_mesh(mesh, options) -> MeshValidity      everything below, counted (with a few example ids)
//   is_conforming(mesh, threads)                      MeshValidity::conforming() of validate_mesh
//   to_json(validity), to_text(validity)              machine and human reports
//   validity_problems(validity)                       one line saying why ok() is false (empty when ok)
//
// What is checked (faces are matched exactly by their 4 corner indices as a set):
//   - faces used by one hex (boundary quads), by exactly two (interior), by more than two (overshared),
//     and interior faces whose two hexes traverse them the same way (one hex folded over the other);
//   - hanging nodes / T-junctions: a boundary-quad vertex that lies on another boundary quad (inside it or
//     on one of its edges, within relative_tolerance x the quad's longest diagonal, measured to the quad's
//     4-triangle fan) without being one of its corners. Every non-conforming contact leaves faces unmatched,
//     so the unmatched (boundary) quads are the only ones that need the geometric test. A vertex at the
//     position of a corner with another index is counted as a coincident vertex (an unmerged seam);
//   - the boundary quads form closed 2-manifolds: every boundary edge in exactly two boundary quads that run
//     it in opposite directions, and the boundary quads around each vertex form a single fan;
//   - boundary components (connected through shared vertices) and V - E + F per component;
//   - when HexMesh::boundary is not empty: its quads against the computed boundary faces (each one a boundary
//     face, listed once, outward, and none missing); reported, not part of ok();
//   - total signed hex volume (24-tet split, quality/hex_metrics.hpp) against the volume the boundary quads
//     enclose (divergence theorem on the same 4-triangle fans): equal up to rounding for a conforming mesh;
//   - inverted hexes (some corner or centre Jacobian <= 0), degenerate hexes (a repeated corner index or a
//     zero-length edge / principal axis), unused points, duplicate hexes (same 8 corners as a set).
// Corner indices out of range throw hexgen::Error (element = the hex). Runs in parallel on
// options.threads; the result does not depend on the thread count.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "../core/hex_mesh.hpp"

HEXGEN_NAMESPACE_BEGIN

struct ValidateOptions {
    int threads = 0;                   ///< worker threads (<= 0: all hardware threads)
    bool check_hanging_nodes = true;   ///< run the geometric T-junction search on the boundary quads
    double relative_tolerance = 1e-6;  ///< "lies on a quad": distance <= this x the quad's longest diagonal
    double volume_relative_tolerance = 1e-9;  ///< volumes match when |hex - enclosed| <= this x |hex|
    std::size_t max_examples = 10;     ///< how many example ids each example list keeps
};

/// One connected piece of the boundary surface.
struct BoundaryComponent {
    std::size_t quads = 0;     ///< F
    std::size_t edges = 0;     ///< E (distinct edges)
    std::size_t vertices = 0;  ///< V
    std::int64_t euler_characteristic = 0;  ///< V - E + F (2 for a sphere, 0 for a torus)
    bool closed_manifold = false;  ///< every edge in two quads, opposite directions, single vertex fans
    double enclosed_volume = 0.0;  ///< signed volume the component encloses (positive when outward)
    /// Genus (2 - chi) / 2 for a closed manifold component, -1 otherwise.
    std::int64_t genus() const { return closed_manifold ? (2 - euler_characteristic) / 2 : -1; }
};

struct MeshValidity {
    std::size_t num_points = 0;
    std::size_t num_hexes = 0;

    // face matching
    std::size_t boundary_faces = 0;     ///< faces used by exactly one hex
    std::size_t interior_faces = 0;     ///< faces shared by exactly two hexes
    std::size_t overshared_faces = 0;   ///< faces shared by three or more hexes
    std::size_t misoriented_interior_faces = 0;  ///< shared by two hexes running it the same direction

    // conformity of the geometry
    bool hanging_nodes_checked = false;  ///< ValidateOptions::check_hanging_nodes was on
    std::size_t hanging_nodes = 0;       ///< vertices lying on a boundary quad they are not a corner of
    std::size_t coincident_vertices = 0; ///< boundary vertices at another corner's position (other index)

    // boundary surface
    std::size_t boundary_edges = 0;              ///< distinct edges of boundary quads
    std::size_t open_boundary_edges = 0;         ///< in one boundary quad only
    std::size_t nonmanifold_boundary_edges = 0;  ///< in three or more boundary quads
    std::size_t inconsistent_boundary_edges = 0; ///< in two boundary quads running it the same direction
    std::size_t boundary_vertices = 0;           ///< distinct vertices of boundary quads
    std::size_t nonmanifold_boundary_vertices = 0;  ///< boundary quads around it form several fans
    std::vector<BoundaryComponent> components;   ///< ordered by their first boundary quad

    // the boundary quads stored in HexMesh::boundary (checked only when the list is not empty)
    std::size_t stored_boundary_quads = 0;       ///< mesh.boundary.size()
    std::size_t stored_boundary_not_boundary = 0;///< stored quads that are not a boundary face (or repeat one)
    std::size_t stored_boundary_inward = 0;      ///< stored quads listed against their hex's outward order
    std::size_t stored_boundary_missing = 0;     ///< boundary faces absent from a non-empty stored list

    // volumes
    double hex_volume = 0.0;       ///< sum of signed hex volumes
    double enclosed_volume = 0.0;  ///< signed volume enclosed by all boundary quads
    double volume_tolerance = 0.0; ///< the absolute tolerance used by volumes_match()

    // elements
    std::size_t inverted_hexes = 0;    ///< non-degenerate, some corner/centre Jacobian <= 0
    std::size_t degenerate_hexes = 0;  ///< repeated corner index or zero-length edge / principal axis
    std::size_t duplicate_hexes = 0;   ///< hexes with the same corner set as an earlier hex
    std::size_t unused_points = 0;     ///< points no hex uses

    // a few examples (lowest ids first, at most ValidateOptions::max_examples each)
    std::vector<Index> example_overshared_face_hexes;  ///< one hex of each overshared face
    std::vector<Index> example_hanging_nodes;          ///< point ids
    std::vector<Index> example_nonmanifold_vertices;   ///< point ids (boundary fans)
    std::vector<Index> example_inverted_hexes;
    std::vector<Index> example_degenerate_hexes;
    std::vector<Index> example_duplicate_hexes;

    /// Faces match: none overshared or misoriented, no hanging node, no coincident vertex, no duplicate hex.
    bool conforming() const {
        return overshared_faces == 0 && misoriented_interior_faces == 0 && hanging_nodes == 0 &&
               coincident_vertices == 0 && duplicate_hexes == 0;
    }
    /// The boundary is a union of closed, consistently oriented 2-manifolds.
    bool boundary_closed_manifold() const {
        return open_boundary_edges == 0 && nonmanifold_boundary_edges == 0 && inconsistent_boundary_edges == 0 &&
               nonmanifold_boundary_vertices == 0;
    }
    /// Total hex volume equals the enclosed volume within ValidateOptions::volume_relative_tolerance.
    bool volumes_match() const {
        const double d = hex_volume - enclosed_volume;
        return (d < 0 ? -d : d) <= volume_tolerance;
    }
    /// The mesh is usable: conforming, closed manifold boundary, no inverted or degenerate hex, and not empty.
    bool ok() const {
        return num_hexes > 0 && conforming() && boundary_closed_manifold() && inverted_hexes == 0 &&
               degenerate_hexes == 0;
    }
};

/// Checks a hex mesh (see the header comment).
inline MeshValidity validate_mesh(const HexMesh& mesh, const ValidateOptions& options = {});

/// True when every face is matched exactly (no overshared face, hanging node or duplicate hex).
inline bool is_conforming(const HexMesh& mesh, int threads = 0);

/// The validity as one JSON object (field names as keys, plus "ok", "conforming", "boundary_closed_manifold",
/// "volumes_match").
inline std::string to_json(const MeshValidity& v);

/// A human report, one finding per line, ending with "valid" or "INVALID: <reasons>".
inline std::string to_text(const MeshValidity& v);

/// Why ok() is false, as a comma-separated list with counts ("3 hanging nodes, 1 inverted hex"); empty
/// when ok().
inline std::string validity_problems(const MeshValidity& v);

HEXGEN_NAMESPACE_END

#include "detail/validate_impl.hpp"
