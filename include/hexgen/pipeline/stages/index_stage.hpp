// hexgen/pipeline/stages/index_stage.hpp
// IndexStage: the SurfaceIndex of the input (orientation repair, winding number) and its diagnostics.
#pragma once
#include <string>

#include "../../boundary/surface_topology.hpp"
#include "../../geometry/surface_diagnostics.hpp"
#include "../pipeline_state.hpp"

HEXGEN_NAMESPACE_BEGIN

/// Builds the SurfaceIndex and diagnoses the input; warnings for open / non-manifold / self-intersecting /
/// inconsistently oriented input. Fails when the surface has no usable triangle.
struct IndexStage {
    bool self_intersections = true;  ///< run the (capped) self-intersection search for the report
    static const char* name() { return "index"; }
    static MeshStage completes() { return MeshStage::tree; }  // never the last one: see Pipeline
    static bool is_prefix() { return true; }
    template <class State>
    void run(State& s, StageReport& st) const {
        auto& r = s.report;
        if (s.index) {  // given by the caller (try_mesh's topology retry): diagnostics already in the report
            st.message = "index reused";
        } else {
            SurfaceDiagnosticsOptions dopt;
            dopt.self_intersections = self_intersections;
            dopt.threads = s.options.threads;
            dopt.max_intersection_work = 20'000'000;
            r.input = diagnose_surface(*s.surface, dopt);
            r.input_topology = surface_topology(*s.surface);
            s.index = std::make_shared<SurfaceIndex>(*s.surface, SurfaceIndexOptions{.threads = s.options.threads});
            r.repairs = s.index->report();
        }
        if (!r.input.closed)
            r.warnings.push_back("input is not closed (" + std::to_string(r.input.num_boundary_edges) + " boundary edges, " +
                                 std::to_string(r.input.num_nonmanifold_edges) +
                                 " non-manifold edges): meshing the region the winding number calls inside");
        if (!r.input.consistently_oriented)
            r.warnings.push_back("input orientation is inconsistent (" + std::to_string(r.input.num_inconsistent_edges) +
                                 " edges); repaired: " + std::to_string(r.repairs.triangles_flipped) + " triangles flipped");
        else if (r.repairs.triangles_flipped > 0)
            r.warnings.push_back("input faced inward: " + std::to_string(r.repairs.triangles_flipped) + " triangles flipped");
        if (r.input.self_intersections_computed && r.input.num_self_intersecting_pairs > 0)
            r.warnings.push_back("input self-intersects (" + std::to_string(r.input.num_self_intersecting_pairs) +
                                 " triangle pairs): meshing the region the winding number calls inside");
        if (r.input.num_degenerate_triangles + r.input.num_duplicate_triangles > 0)
            r.warnings.push_back(std::to_string(r.input.num_degenerate_triangles) + " degenerate and " +
                                 std::to_string(r.input.num_duplicate_triangles) + " duplicate triangles ignored");
        st.cells = static_cast<std::size_t>(s.surface->num_triangles());
    }
};

HEXGEN_NAMESPACE_END
