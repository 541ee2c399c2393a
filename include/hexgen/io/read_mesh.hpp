// hexgen/io/read_mesh.hpp
// read_mesh: loads a hex mesh written by write_mesh or by another mesher.
//
// Formats, chosen by extension (.vtu .vtk .msh .mesh .inp, case-insensitive), else by the first bytes:
//   .vtu   VTK XML UnstructuredGrid: ascii, binary (inline base64) and appended (raw or base64) arrays,
//          UInt32 / UInt64 headers, either byte order, several pieces, zlib compression (built-in inflate).
//   .vtk   legacy VTK UNSTRUCTURED_GRID, ASCII or BINARY, classic CELLS lists or 5.x OFFSETS/CONNECTIVITY.
//   .msh   Gmsh MSH 4.1 and 2.2, ASCII or binary.
//   .mesh  MEDIT ASCII.
//   .inp   Abaqus input (nodes, C3D8* elements, element sets, element-based surfaces).
// Output: a HexMesh with every point of the file, the hexahedra only (other cells are skipped and counted
// in ReadMeshInfo::skipped_cells), integer cell data as cell_attributes (VTU/VTK integer arrays, MSH
// "region" + integer $ElementData, MEDIT "region", INP per-value element sets; float arrays such as the
// scaled Jacobian are dropped) and boundary quads where the format has them (MSH quads, MEDIT
// Quadrilaterals, INP surfaces), their hex and face filled in when the quad is a face of a hex.
// Counts in the file are checked against the file size before anything is allocated; a malformed file
// throws hexgen::Error with the file and the line (text) or byte offset (binary).
#pragma once
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>

#include "../core/error.hpp"
#include "../core/hex_mesh.hpp"
#include "detail/mesh_common.hpp"
#include "detail/mesh_inp_reader.hpp"
#include "detail/mesh_input.hpp"
#include "detail/mesh_medit_reader.hpp"
#include "detail/mesh_msh_reader.hpp"
#include "detail/mesh_vtk_reader.hpp"
#include "detail/mesh_vtu_reader.hpp"

HEXGEN_NAMESPACE_BEGIN

/// What read_mesh found besides the mesh.
struct ReadMeshInfo {
    std::string format;                                 ///< "vtu", "vtk", "msh41", "msh22", "medit" or "inp"
    bool binary = false;                                ///< the file held binary data
    std::int64_t skipped_cells = 0;                     ///< cells that are not hexahedra (boundary quads not counted)
    std::map<std::string, std::int64_t> skipped_by_type;///< the same by type name ("tetra", "triangle", ...)
};

/// Reads a hex mesh and reports the format and skipped cells in info.
inline HexMesh read_mesh(const std::filesystem::path& path, ReadMeshInfo& info) {
    const std::vector<char> bytes = detail::mesh_io::read_file_bytes(path);
    const std::string file = path.string();
    std::string ext = detail::mesh_io::lower_extension(path);
    if (ext != ".vtu" && ext != ".vtk" && ext != ".msh" && ext != ".mesh" && ext != ".inp") {
        std::size_t i = 0;
        while (i < bytes.size() && detail::mesh_io::is_space(bytes[i])) ++i;
        const std::string_view head(bytes.data() + i, std::min<std::size_t>(bytes.size() - i, 64));
        if (head.rfind("<?xml", 0) == 0 || head.rfind("<VTKFile", 0) == 0)
            ext = ".vtu";
        else if (head.rfind("# vtk", 0) == 0)
            ext = ".vtk";
        else if (head.rfind("$MeshFormat", 0) == 0)
            ext = ".msh";
        else if (head.rfind("MeshVersionFormatted", 0) == 0)
            ext = ".mesh";
        else if (head.rfind("*", 0) == 0)
            ext = ".inp";
        else
            throw Error("unknown mesh format (expected .vtu, .vtk, .msh, .mesh or .inp)", {file});
    }
    detail::mesh_io::ReadStats stats;
    HexMesh mesh;
    if (ext == ".vtu")
        mesh = detail::mesh_io::read_vtu(bytes, file, stats);
    else if (ext == ".vtk")
        mesh = detail::mesh_io::read_vtk_legacy(bytes, file, stats);
    else if (ext == ".msh")
        mesh = detail::mesh_io::read_msh(bytes, file, stats);
    else if (ext == ".mesh")
        mesh = detail::mesh_io::read_medit(bytes, file, stats);
    else
        mesh = detail::mesh_io::read_inp(bytes, file, stats);
    detail::mesh_io::resolve_boundary_faces(mesh.hexes, mesh.boundary);
    info = ReadMeshInfo{};
    info.format = stats.format;
    info.binary = stats.binary;
    info.skipped_by_type = stats.skipped;
    for (const auto& [type, n] : stats.skipped) info.skipped_cells += n;
    return mesh;
}

/// Reads a hex mesh (see the overload with ReadMeshInfo for what was skipped).
inline HexMesh read_mesh(const std::filesystem::path& path) {
    ReadMeshInfo info;
    return read_mesh(path, info);
}

HEXGEN_NAMESPACE_END
