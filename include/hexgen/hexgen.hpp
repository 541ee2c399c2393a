// hexgen/hexgen.hpp — the umbrella header.
//
// hexgen turns a closed triangle surface into an adaptive, conforming, all-hexahedral mesh
// (octree or rhombic-dodecahedral tree, 2-refinement by pillowing and templates).
// Include this one header to get the whole public API; every stage also has its own headers.
#pragma once
#include "core/config.hpp"
#include "core/error.hpp"
#include "core/hex_mesh.hpp"
#include "core/progress.hpp"
#include "core/surface_mesh.hpp"
#include "core/types.hpp"
