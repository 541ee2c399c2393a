// hexgen/io/read_surface.hpp
// Reading a closed (or not) triangle surface from OBJ, STL (ASCII or binary), OFF or PLY.
//
//   SurfaceMesh read_surface(path)                          format from the extension (.obj .stl .off .ply,
//                                                           any letter case)
//   SurfaceMesh read_surface_from_memory(bytes, format, name)  format "obj" / "stl" / "off" / "ply"
//
// Output: points, triangles (polygons fan-split) and source_polygon (polygon id of each triangle). STL
// corners are welded by exact coordinates; the other formats keep the file's vertices as they are
// (unreferenced or duplicate vertices included; see geometry/surface_diagnostics.hpp).
// The whole file is read into memory and parsed by hand-written, locale-independent scanners
// (std::from_chars). Bad input throws hexgen::Error naming the file (or `name`) and a line (text) or
// byte offset (binary): empty file, unknown format, bad numbers, NaN/Inf coordinates, index 0 or out of
// range, truncated data, counts that cannot fit the file (checked before allocating), no triangles.
#pragma once
#include <filesystem>
#include <string>
#include <string_view>

#include "../core/error.hpp"
#include "../core/surface_mesh.hpp"
#include "detail/surface_common.hpp"
#include "detail/surface_obj.hpp"
#include "detail/surface_off.hpp"
#include "detail/surface_ply.hpp"
#include "detail/surface_stl.hpp"

HEXGEN_NAMESPACE_BEGIN

/// Parses a surface held in memory. format: "obj", "stl", "off" or "ply" (any case, a leading '.' is
/// allowed). name is used in error messages in place of a file name.
inline SurfaceMesh read_surface_from_memory(std::string_view bytes, std::string_view format,
                                            std::string_view name = "<memory>") {
    std::string f = detail::ascii_lower(format);
    if (!f.empty() && f[0] == '.') f.erase(0, 1);
    if (bytes.empty() && (f == "obj" || f == "stl" || f == "off" || f == "ply"))
        detail::fail_file(name, "empty file");
    if (f == "obj") return detail::parse_obj(bytes, name);
    if (f == "stl") return detail::parse_stl(bytes, name);
    if (f == "off") return detail::parse_off(bytes, name);
    if (f == "ply") return detail::parse_ply(bytes, name);
    detail::fail_file(name, "unknown surface format '" + std::string(format.substr(0, 32)) +
                                "' (supported: obj, stl, off, ply)");
}

/// Reads a surface file; the format comes from the extension (.obj .stl .off .ply, case-insensitive).
inline SurfaceMesh read_surface(const std::filesystem::path& path) {
    const std::string ext = detail::ascii_lower(path.extension().string());
    if (ext != ".obj" && ext != ".stl" && ext != ".off" && ext != ".ply")
        detail::fail_file(path.string(), "unknown surface file extension '" + path.extension().string() +
                                             "' (supported: .obj .stl .off .ply)");
    const std::string bytes = detail::read_file_bytes(path);
    return read_surface_from_memory(bytes, ext, path.string());
}

HEXGEN_NAMESPACE_END
