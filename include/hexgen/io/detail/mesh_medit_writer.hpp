// hexgen/io/detail/mesh_medit_writer.hpp (private)
// MEDIT ASCII (.mesh) writer: "MeshVersionFormatted 2", "Dimension 3", Vertices (reference 0),
// Quadrilaterals (the boundary quads, outward, reference = boundary tag), Hexahedra (reference = the
// "region" attribute, 0 without one), End. Indices are 1-based. Other cell attributes have no place in
// the format and are not written.
#pragma once
#include "mesh_common.hpp"
#include "mesh_output.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail::mesh_io {

inline void write_medit(const HexMesh& m, AtomicFile& file) {
    OutBuffer out(file);
    out << "MeshVersionFormatted 2\n\nDimension 3\n\nVertices\n" << m.points.size() << '\n';
    for (const Point& p : m.points) {
        out << p.x() << ' ' << p.y() << ' ' << p.z() << " 0\n";
        out.maybe_flush();
    }
    if (!m.boundary.empty()) {
        out << "\nQuadrilaterals\n" << m.boundary.size() << '\n';
        for (const BoundaryQuad& q : m.boundary) {
            for (Index v : q.nodes) out << std::int64_t(v) + 1 << ' ';
            out << q.tag << '\n';
            out.maybe_flush();
        }
    }
    const auto it = m.cell_attributes.find("region");
    const std::int32_t* region = it == m.cell_attributes.end() ? nullptr : it->second.data();
    out << "\nHexahedra\n" << m.hexes.size() << '\n';
    for (std::size_t h = 0; h < m.hexes.size(); ++h) {
        for (Index v : m.hexes[h]) out << std::int64_t(v) + 1 << ' ';
        out << (region ? region[h] : 0) << '\n';
        out.maybe_flush();
    }
    out << "\nEnd\n";
    out.flush();
}

}  // namespace detail::mesh_io
HEXGEN_NAMESPACE_END
