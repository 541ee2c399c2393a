// hexgen/core/hex_mesh.hpp
// HexMesh: an all-hexahedral mesh.
//
//   points            vertex positions
//   hexes             8 corner indices per hex, VTK order (see hex_topology.hpp); positive = right-handed
//   cell_attributes   named per-hex integer data (e.g. "level", "region"); each vector has hexes.size() entries
//   boundary          tagged boundary quads: the hex, its local face (0..5 = Abaqus S1..S6), the 4 corner
//                     indices listed outward, and an integer tag (surface patch / physical group; 0 by default)
// Writers emit cell_attributes as cell data where the format allows and the boundary quads as surface
// elements / sets.
#pragma once
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "hex_topology.hpp"
#include "types.hpp"

HEXGEN_NAMESPACE_BEGIN

struct BoundaryQuad {
    Quad nodes{};             ///< corner indices, counter-clockwise seen from outside
    Index hex = invalid_index;///< the hex this quad is a face of (invalid_index if unknown)
    std::int8_t face = -1;    ///< local face of that hex, 0..5 (Abaqus S1..S6), -1 if unknown
    std::int32_t tag = 0;     ///< boundary tag
};

struct HexMesh {
    std::vector<Point> points;
    std::vector<Hex> hexes;
    std::map<std::string, std::vector<std::int32_t>> cell_attributes;
    std::vector<BoundaryQuad> boundary;

    Index num_points() const { return static_cast<Index>(points.size()); }
    Index num_hexes() const { return static_cast<Index>(hexes.size()); }

    /// Corner positions of hex h.
    std::array<Point, 8> corners(Index h) const {
        std::array<Point, 8> c;
        for (int i = 0; i < 8; ++i) c[i] = points[hexes[h][i]];
        return c;
    }
    /// Outward face f (0..5) of hex h as point indices.
    Quad face(Index h, int f) const {
        const auto& t = hex_topology::faces[f];
        return {hexes[h][t[0]], hexes[h][t[1]], hexes[h][t[2]], hexes[h][t[3]]};
    }
    /// Bounding box of the points.
    Box bounding_box() const {
        Box b;
        for (const Point& p : points) b.extend(p);
        return b;
    }
};

/// Fills mesh.boundary with every hex face not shared with another hex (exact match of the 4 corner
/// indices as a set), tagged 0, outward. Faces used by three or more hexes are not boundary and are
/// left to the validity checker to report.
HexMesh& compute_boundary(HexMesh& mesh);

HEXGEN_NAMESPACE_END

#include "detail/hex_mesh_impl.hpp"
