// hexgen/geometry/polyline_projection.hpp
// Closest point on a polyline (a feature curve), given as a sequence of points or as a list of surface edges.
//
// closest_point_on_polyline(p, polyline)   polyline = points q0, q1, ..., q(n-1); segment i is (q_i, q_i+1).
//   Returns the closest point, the segment index i, the parameter t in [0,1] along it
//   (point = q_i + t (q_i+1 - q_i)) and the distance. A single point is a polyline of one "segment" 0 with t = 0.
//   Empty input -> hexgen::Error.
// closest_point_on_edges(p, points, edges)  the same over a set of edges (pairs of indices into points);
//   segment is the index in edges, t runs from edges[i][0] to edges[i][1].
// Both are linear scans (feature curves are short); ties keep the lowest segment index.
#pragma once
#include <array>
#include <limits>
#include <span>

#include "../core/error.hpp"
#include "../core/types.hpp"
#include "closest_point_triangle.hpp"

HEXGEN_NAMESPACE_BEGIN

/// Closest point on a curve: the point, the segment it lies on, its parameter on that segment and the distance.
struct CurvePoint {
    Point point = Point::Zero();   ///< the closest point
    Index segment = invalid_index; ///< segment index (polyline: i for (q_i, q_i+1); edge list: index in the list)
    double t = 0.0;                ///< parameter in [0,1] along the segment
    double distance = std::numeric_limits<double>::infinity(); ///< |p - point|
};

namespace detail {
/// Replaces `best` by the closest point of p on segment `segment` = [a, b] when that is closer than
/// sqrt(best2) (best2 holds the squared distance of `best`).
inline void keep_closer_on_segment(const Point& p, const Point& a, const Point& b, Index segment, CurvePoint& best,
                                   double& best2) {
    const double t = closest_point_on_segment(p, a, b);
    const Point q = a + t * (b - a);
    const double d2 = (p - q).squaredNorm();
    if (d2 < best2) {
        best2 = d2;
        best.point = q;
        best.segment = segment;
        best.t = t;
    }
}
}  // namespace detail

/// Closest point of p on the polyline q0..q(n-1) (open; repeat q0 at the end for a closed loop).
inline CurvePoint closest_point_on_polyline(const Point& p, std::span<const Point> polyline) {
    if (polyline.empty()) throw Error("closest_point_on_polyline: the polyline has no points");
    CurvePoint best;
    if (polyline.size() == 1) {
        best.point = polyline[0];
        best.segment = 0;
        best.distance = (p - polyline[0]).norm();
        return best;
    }
    double best2 = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i + 1 < polyline.size(); ++i) {
        detail::keep_closer_on_segment(p, polyline[i], polyline[i + 1], static_cast<Index>(i), best, best2);
    }
    best.distance = std::sqrt(best2);
    return best;
}

/// Closest point of p on a set of edges (index pairs into points), e.g. the surface edges of a feature curve.
inline CurvePoint closest_point_on_edges(const Point& p, std::span<const Point> points,
                                         std::span<const std::array<Index, 2>> edges) {
    if (edges.empty()) throw Error("closest_point_on_edges: no edges given");
    CurvePoint best;
    double best2 = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < edges.size(); ++i) {
        const Index ia = edges[i][0], ib = edges[i][1];
        if (ia < 0 || ib < 0 || static_cast<std::size_t>(ia) >= points.size() ||
            static_cast<std::size_t>(ib) >= points.size())
            throw Error("closest_point_on_edges: edge vertex index out of range",
                        ErrorLocation{{}, -1, -1, static_cast<std::int64_t>(i)});
        detail::keep_closer_on_segment(p, points[ia], points[ib], static_cast<Index>(i), best, best2);
    }
    best.distance = std::sqrt(best2);
    return best;
}

HEXGEN_NAMESPACE_END
