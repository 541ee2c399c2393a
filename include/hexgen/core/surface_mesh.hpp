// hexgen/core/surface_mesh.hpp
// SurfaceMesh: a triangle surface as read from a file.
//
//   points            n x 3 vertex positions
//   triangles         m triangles, indices into points (polygons are fan-triangulated on read)
//   source_polygon    for each triangle, the index of the polygon of the file it came from
//                     (equal to the triangle index when the file held triangles only)
// No validity is implied: it may be open, non-manifold, self-intersecting or inconsistently oriented;
// see geometry/ for diagnostics and repair.
#pragma once
#include <vector>

#include "types.hpp"

HEXGEN_NAMESPACE_BEGIN

struct SurfaceMesh {
    std::vector<Point> points;
    std::vector<Tri> triangles;
    std::vector<Index> source_polygon;

    Index num_points() const { return static_cast<Index>(points.size()); }
    Index num_triangles() const { return static_cast<Index>(triangles.size()); }

    /// Bounding box of the points.
    Box bounding_box() const {
        Box b;
        for (const Point& p : points) b.extend(p);
        return b;
    }
};

HEXGEN_NAMESPACE_END
