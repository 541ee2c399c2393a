// hexgen/io/detail/mesh_medit_reader.hpp (private)
// MEDIT ASCII (.mesh) reader.
//
// Input: the file's bytes ("MeshVersionFormatted 1|2", "Dimension 3", sections, "End"; '#' comments).
// Output: a HexMesh with the Vertices, the Hexahedra (repeated sections are appended) (reference -> "region" attribute, left out when every
// reference is 0), the Quadrilaterals as boundary quads (reference -> tag); Edges, Triangles, Tetrahedra,
// Prisms, Pyramids are counted as skipped; the other known sections (Corners, Ridges, Required*,
// Normals, Tangents, ...) are skipped. An unknown keyword or Dimension 2 is an Error.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "../../core/hex_mesh.hpp"
#include "mesh_input.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail::mesh_io {

inline HexMesh read_medit(const std::vector<char>& bytes, const std::string& file, ReadStats& stats) {
    MeshCursor cur(bytes.data(), bytes.data() + bytes.size(), file);
    stats.format = "medit";
    auto skip_comments = [&] {
        for (;;) {
            cur.skip_space();
            if (!cur.at_end() && *cur.pos() == '#')
                cur.skip_line();
            else
                return;
        }
    };
    auto count = [&](std::size_t min_bytes, const char* what) {
        skip_comments();
        const auto n = cur.integer<std::int64_t>("an entity count");
        cur.check_count(n, min_bytes, what);
        return n;
    };
    auto integer = [&](const char* what) {
        skip_comments();
        return cur.integer<std::int64_t>(what);
    };
    HexMesh mesh;
    std::vector<std::int32_t> region;
    bool any_region = false, have_version = false;
    for (;;) {
        skip_comments();
        if (cur.at_end()) break;
        const char* at = cur.pos();
        const std::string kw = to_lower(cur.token());
        if (kw == "meshversionformatted") {
            integer("a version");
            have_version = true;
        } else if (kw == "dimension") {
            const auto d = integer("a dimension");
            if (d != 3) cur.fail("Dimension " + std::to_string(d) + " is not supported (3D meshes only)", at);
        } else if (kw == "vertices") {
            const auto n = count(8, "vertex");
            const std::size_t first = mesh.points.size();
            mesh.points.resize(first + static_cast<std::size_t>(n));
            for (std::size_t i = first; i < mesh.points.size(); ++i) {
                Point& p = mesh.points[i];
                p.x() = cur.real("a coordinate");
                p.y() = cur.real("a coordinate");
                p.z() = cur.real("a coordinate");
                cur.integer<std::int64_t>("a vertex reference");
            }
        } else if (kw == "hexahedra") {
            const auto n = count(18, "hexahedron");
            const std::int64_t first = mesh.num_hexes();
            mesh.hexes.resize(static_cast<std::size_t>(first + n));
            region.resize(static_cast<std::size_t>(first + n));
            const std::int64_t np = mesh.num_points();
            for (std::int64_t h = first; h < first + n; ++h) {
                for (int k = 0; k < 8; ++k) {
                    const char* vat = (cur.skip_space(), cur.pos());
                    const auto v = cur.integer<std::int64_t>("a vertex index");
                    if (v < 1 || v > np) cur.fail("hexahedron " + std::to_string(h + 1) + " vertex " + std::to_string(v) + " is out of range 1.." + std::to_string(np), vat);
                    mesh.hexes[h][k] = static_cast<Index>(v - 1);
                }
                const auto r = cur.integer<std::int64_t>("a reference");
                region[h] = static_cast<std::int32_t>(r);
                any_region = any_region || r != 0;
            }
        } else if (kw == "quadrilaterals") {
            const auto n = count(10, "quadrilateral");
            const std::int64_t first = static_cast<std::int64_t>(mesh.boundary.size());
            mesh.boundary.resize(static_cast<std::size_t>(first + n));
            const std::int64_t np = mesh.num_points();
            for (std::int64_t q = first; q < first + n; ++q) {
                for (int k = 0; k < 4; ++k) {
                    const char* vat = (cur.skip_space(), cur.pos());
                    const auto v = cur.integer<std::int64_t>("a vertex index");
                    if (v < 1 || v > np) cur.fail("quadrilateral " + std::to_string(q + 1) + " vertex " + std::to_string(v) + " is out of range", vat);
                    mesh.boundary[q].nodes[k] = static_cast<Index>(v - 1);
                }
                mesh.boundary[q].tag = static_cast<std::int32_t>(cur.integer<std::int64_t>("a reference"));
            }
        } else if (kw == "edges" || kw == "triangles" || kw == "tetrahedra" || kw == "prisms" || kw == "pyramids") {
            const int per = kw == "edges" ? 3 : kw == "triangles" ? 4 : kw == "tetrahedra" ? 5 : kw == "prisms" ? 7 : 6;
            const auto n = count(2 * per, "element");
            for (std::int64_t e = 0; e < n * per; ++e) cur.integer<std::int64_t>("an index");
            if (n) stats.skipped[kw == "edges" ? "line" : kw == "triangles" ? "triangle" : kw == "tetrahedra" ? "tetra" : kw == "prisms" ? "wedge" : "pyramid"] += n;
        } else if (kw == "corners" || kw == "ridges" || kw == "requiredvertices" || kw == "requirededges" || kw == "requiredtriangles" ||
                   kw == "requiredquadrilaterals" || kw == "normalatvertices" || kw == "tangentatvertices" || kw == "normals" ||
                   kw == "tangents" || kw == "normalattrianglevertices" || kw == "normalatquadrilateralvertices") {
            const int per = (kw == "normals" || kw == "tangents" || kw == "normalattrianglevertices" || kw == "normalatquadrilateralvertices") ? 3
                            : (kw == "normalatvertices" || kw == "tangentatvertices")                                                           ? 2
                                                                                                                                                 : 1;
            const auto n = count(2 * per, "entry");
            for (std::int64_t e = 0; e < n * per; ++e) cur.real("a value");
        } else if (kw == "end") {
            break;
        } else {
            cur.fail("unknown MEDIT keyword \"" + kw + "\"", at);
        }
    }
    if (!have_version) cur.fail("not a MEDIT file (no MeshVersionFormatted)", cur.begin());
    if (any_region) mesh.cell_attributes["region"] = std::move(region);
    return mesh;
}

}  // namespace detail::mesh_io
HEXGEN_NAMESPACE_END
