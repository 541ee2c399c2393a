// hexgen/hexgen.hpp — the umbrella header.
//
// hexgen turns a closed triangle surface into an adaptive, conforming, all-hexahedral mesh
// (octree or rhombic-dodecahedral tree, 2-refinement by pillowing and templates, buffer-zone
// clearance, projection, quality improvement). Include this one header to get the whole public API;
// every stage also has its own headers (one folder per pipeline stage):
//
//   core/      ids, Point, SurfaceMesh, HexMesh, Error, Progress, parallel_for
//   io/        read_surface, write_surface, read_mesh, write_mesh (vtu vtk msh mesh inp)
//   geometry/  SurfaceIndex (closest point, fast winding number, signed distance), diagnose_surface
//   tree/      Tree<CubeCell>, Tree<RhombicCell>, refinement criteria, 2:1 balance
//   conform/   conform<TwoRefinement> (pillowing + templates), ThreeRefinement baselines, validate_mesh
//   boundary/  buffer-zone clearance, projection and buffer layers
//   quality/   scaled Jacobian, quality summary, untangling, smoothing, boundary pillowing
//   features/  sharp-feature detection, feature files, preservation
//   pipeline/  hexgen::mesh(surface, options) -> MeshResult, report, pictures, inspect
//
// Usage:
//   hexgen::SurfaceMesh s = hexgen::read_surface("bunny.obj");
//   hexgen::MeshResult r = hexgen::mesh(s, hexgen::MeshOptions{});
//   hexgen::write_mesh(r.mesh, "bunny.vtu");
#pragma once
#include "core/config.hpp"
#include "core/error.hpp"
#include "core/hex_mesh.hpp"
#include "core/parallel.hpp"
#include "core/progress.hpp"
#include "core/surface_mesh.hpp"
#include "core/types.hpp"

#include "io/io.hpp"

#include "geometry/surface_diagnostics.hpp"
#include "geometry/surface_index.hpp"

#include "tree/criteria.hpp"
#include "tree/cube_cell.hpp"
#include "tree/leaf_target.hpp"
#include "tree/rhombic_cell.hpp"
#include "tree/tree.hpp"

#include "boundary/local_thickness.hpp"

#include "conform/three_refinement.hpp"
#include "conform/two_refinement.hpp"
#include "conform/validate.hpp"

#include "features/detect_features.hpp"
#include "features/feature_file.hpp"
#include "features/feature_set.hpp"
#include "features/preserve_features.hpp"

#include "quality/hex_metrics.hpp"
#include "quality/improve.hpp"
#include "quality/quality_summary.hpp"
#include "quality/scaled_jacobian.hpp"
#include "quality/surface_fit.hpp"

#include "pipeline/inspect.hpp"
#include "pipeline/mesh.hpp"
