// hexgen/io/io.hpp — the io umbrella: surface readers / writers and hex-mesh writers / readers.
//   read_surface.hpp   OBJ / STL / OFF / PLY -> SurfaceMesh
//   write_surface.hpp  SurfaceMesh -> file
//   write_mesh.hpp     HexMesh -> .vtu .vtk .msh .mesh .inp
//   read_mesh.hpp      .vtu .vtk .msh .mesh .inp -> HexMesh
#pragma once
#include "read_mesh.hpp"
#include "read_surface.hpp"
#include "write_mesh.hpp"
#include "write_surface.hpp"
