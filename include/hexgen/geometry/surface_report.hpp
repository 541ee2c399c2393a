// hexgen/geometry/surface_report.hpp
// SurfaceReport: what SurfaceIndex repaired in its input surface and what it could not repair.
//
// Filled by the SurfaceIndex constructor (see orientation_repair.hpp for the orientation part).
// Triangle ids are those of the input surface (the repaired surface keeps the same triangles in the
// same order; only the vertex order of flipped triangles changes).
#pragma once
#include <vector>

#include "../core/types.hpp"

HEXGEN_NAMESPACE_BEGIN

struct SurfaceReport {
    // --- what the queries use -------------------------------------------------------------------
    Index triangles = 0;             ///< triangles of the input
    Index used_triangles = 0;        ///< triangles the queries use (not degenerate, not duplicate)
    Index degenerate_triangles = 0;  ///< zero-area triangles (or invalid repeated vertex), skipped by queries
    Index duplicate_triangles = 0;   ///< same three vertices as an earlier triangle (any order), skipped

    // --- orientation repair (repaired) ----------------------------------------------------------
    bool orientation_repaired = false; ///< repair ran (SurfaceIndexOptions::repair_orientation)
    Index components = 0;            ///< patches of used triangles connected through manifold edges
    Index closed_components = 0;     ///< of those, patches without boundary / non-manifold edges / conflicts
    Index components_flipped = 0;    ///< patches reversed as a whole to face outward
    Index triangles_flipped = 0;     ///< triangles whose vertex order differs from the input
    std::vector<Index> flipped_triangles; ///< their ids, ascending

    // --- defects left as they are (not repairable here) -----------------------------------------
    Index boundary_edges = 0;        ///< edges of exactly one used triangle (holes, open surface)
    Index non_manifold_edges = 0;    ///< edges of more than two used triangles
    Index orientation_conflicts = 0; ///< manifold edges still traversed the same way by both triangles
                                     ///< after repair (non-orientable patch, e.g. a Moebius strip)
    Index self_intersections = -1;   ///< intersecting triangle pairs; -1 = not checked (SurfaceIndex does not)

    /// No boundary and no non-manifold edges among the used triangles.
    bool closed() const { return boundary_edges == 0 && non_manifold_edges == 0; }
    /// Every manifold edge is consistently oriented.
    bool consistently_oriented() const { return orientation_conflicts == 0; }
};

HEXGEN_NAMESPACE_END
