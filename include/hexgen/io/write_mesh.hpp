// hexgen/io/write_mesh.hpp
// write_mesh: saves a HexMesh in the format named by the file extension (case-insensitive).
//
//   .vtu   VTK XML UnstructuredGrid. Binary (default): appended raw data, UInt64 headers, host byte order.
//          ascii: inline ASCII arrays. Cells: the hexes (VTK_HEXAHEDRON); cell data: every cell attribute
//          (Int32) and, when scaled_jacobian, "scaled_jacobian" (Float64).
//   .vtk   legacy VTK "# vtk DataFile Version 3.0" UNSTRUCTURED_GRID, BINARY (big-endian) or ASCII, same
//          cells and cell data as .vtu.
//   .msh   Gmsh MSH 4.1 (msh_version 41, default) or 2.2 (msh_version 22), binary unless ascii. Hexes in
//          one volume / 3D physical group "region_<v>" per region value, boundary quads in one surface /
//          2D physical group "boundary_<tag>" per tag, other cell attributes as $ElementData.
//   .mesh  MEDIT ASCII, "MeshVersionFormatted 2": Vertices, Quadrilaterals (boundary, ref = tag),
//          Hexahedra (ref = region).
//   .inp   Abaqus: *NODE, *ELEMENT TYPE=C3D8, *ELSET/*NSET for all and per region (and per value of the
//          other attributes with few values), *SURFACE per boundary tag with element-face pairs S1..S6.
// Boundary quads are written outward with their tags where the format holds surface elements (MSH, MEDIT,
// INP); VTU/VTK hold only the hexes.
//
// A file is written whole or not at all: the data goes to a temporary file in the same folder that is
// renamed over the target at the end. Any error (missing folder, unknown extension, a hex index out of
// range, a full disk) removes the temporary, leaves an existing target untouched and throws hexgen::Error.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "../core/error.hpp"
#include "../core/hex_mesh.hpp"
#include "detail/mesh_common.hpp"
#include "detail/mesh_inp_writer.hpp"
#include "detail/mesh_medit_writer.hpp"
#include "detail/mesh_msh_writer.hpp"
#include "detail/mesh_output.hpp"
#include "detail/mesh_vtk_writer.hpp"
#include "detail/mesh_vtu_writer.hpp"

HEXGEN_NAMESPACE_BEGIN

/// How write_mesh writes.
struct WriteOptions {
    bool ascii = false;           ///< text instead of binary for .vtu, .vtk and .msh (.mesh and .inp are always text)
    bool scaled_jacobian = true;  ///< add the per-hex scaled Jacobian (Float64 cell data) to .vtu / .vtk
    int msh_version = 41;         ///< .msh version: 41 (MSH 4.1) or 22 (MSH 2.2)
    int threads = 0;              ///< threads for the scaled Jacobian (<= 0: all hardware threads)
};

/// Writes mesh to path; the format is chosen by the extension (.vtu .vtk .msh .mesh .inp).
/// Throws hexgen::Error on an unknown extension, invalid mesh data or an I/O failure; the target is then
/// left as it was.
inline void write_mesh(const HexMesh& mesh, const std::filesystem::path& path, const WriteOptions& options = {}) {
    const std::string ext = detail::mesh_io::lower_extension(path);
    enum class Fmt { vtu, vtk, msh, medit, inp } fmt;
    if (ext == ".vtu")
        fmt = Fmt::vtu;
    else if (ext == ".vtk")
        fmt = Fmt::vtk;
    else if (ext == ".msh")
        fmt = Fmt::msh;
    else if (ext == ".mesh")
        fmt = Fmt::medit;
    else if (ext == ".inp")
        fmt = Fmt::inp;
    else
        throw Error("unknown mesh file extension \"" + ext + "\" (expected .vtu, .vtk, .msh, .mesh or .inp)", {path.string()});
    if (fmt == Fmt::msh && options.msh_version != 41 && options.msh_version != 22)
        throw Error("WriteOptions::msh_version must be 41 or 22, not " + std::to_string(options.msh_version), {path.string()});

    detail::mesh_io::validate_for_writing(mesh, path);

    const HexMesh* src = &mesh;
    HexMesh resolved;  // for .inp: boundary quads need their hex and face
    if (fmt == Fmt::inp) {
        bool need = false;
        for (const BoundaryQuad& b : mesh.boundary) need = need || b.hex == invalid_index || b.face < 0;
        if (need) {
            resolved.boundary = mesh.boundary;
            if (detail::mesh_io::resolve_boundary_faces(mesh.hexes, resolved.boundary) != 0) {
                for (std::size_t q = 0; q < resolved.boundary.size(); ++q)
                    if (resolved.boundary[q].hex == invalid_index || resolved.boundary[q].face < 0)
                        throw Error("boundary quad is not a face of any hex (Abaqus surfaces need element faces)",
                                    {path.string(), -1, -1, static_cast<std::int64_t>(q)});
            }
            resolved.points = mesh.points;
            resolved.hexes = mesh.hexes;
            resolved.cell_attributes = mesh.cell_attributes;
            src = &resolved;
        }
    }

    std::vector<double> sj;
    std::vector<detail::mesh_io::CellArray> cells;
    if (fmt == Fmt::vtu || fmt == Fmt::vtk) {
        for (const auto& [name, values] : mesh.cell_attributes) cells.push_back({name, values.data(), nullptr, true});
        if (options.scaled_jacobian && !mesh.cell_attributes.count("scaled_jacobian")) {
            sj = detail::mesh_io::scaled_jacobians(mesh, options.threads);
            cells.push_back({"scaled_jacobian", nullptr, sj.data(), false});
        }
    }

    detail::mesh_io::AtomicFile file(path);
    switch (fmt) {
        case Fmt::vtu: detail::mesh_io::write_vtu(*src, cells, options.ascii, file); break;
        case Fmt::vtk: detail::mesh_io::write_vtk_legacy(*src, cells, options.ascii, file); break;
        case Fmt::msh:
            if (options.msh_version == 22)
                detail::mesh_io::write_msh22(*src, options.ascii, file);
            else
                detail::mesh_io::write_msh41(*src, options.ascii, file);
            break;
        case Fmt::medit: detail::mesh_io::write_medit(*src, file); break;
        case Fmt::inp: detail::mesh_io::write_inp(*src, file); break;
    }
    file.commit();
}

HEXGEN_NAMESPACE_END
