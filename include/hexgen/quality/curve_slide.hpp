// hexgen/quality/curve_slide.hpp
// CurveSlide: the move rule of vertices that must stay on a curve (sharp-feature chain nodes) in the quality
// passes. Such a vertex is locked for the passes (the caller's `locked`) and, when a CurveSlide is given
// (the passes' `slide` option), it is not fixed but slides: a move d from x becomes the projection of d onto
// the curve's tangent at x (the direction of the curve segment closest to x), then the point x + d' is put back
// onto the curve polyline (its closest point). Vertices without a curve (corners, everything else) are
// unaffected by this rule: a locked vertex without a curve stays fixed.
//
//   CurveSlide slide;
//   slide.add_curve(polyline);              // curve id 0, 1, ...
//   slide.set(v, curve_id);                 // vertex v slides along that curve
//   opts.locked = ...;  opts.slide = &slide;  // v also locked: without the slide option it does not move
//
// The passes that honour it (their `slide` option): untangle, optimize_worst, geometric_flow,
// optimize_patches, raise_mean and improve_quality (which passes it on to all of them); the surface fit and
// the re-projection leave locked vertices where they are. Cost: a linear scan of the curve per projection
// (feature curves are short). Invariant: a vertex moved by this rule lies on its curve polyline.
#pragma once
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "../core/error.hpp"
#include "../core/types.hpp"
#include "../geometry/polyline_projection.hpp"

HEXGEN_NAMESPACE_BEGIN

class CurveSlide {
public:
    /// Adds a curve (polyline of at least two points; a closed curve repeats its first point); returns its id.
    Index add_curve(std::vector<Point> polyline) {
        if (polyline.size() < 2) throw Error("curve slide: a curve needs at least two points");
        curves_.push_back(std::move(polyline));
        return static_cast<Index>(curves_.size() - 1);
    }
    /// Vertex v slides along curve c (invalid_index: it does not slide).
    void set(Index v, Index c) {
        if (v < 0) throw Error("curve slide: negative vertex id");
        if (c != invalid_index && (c < 0 || c >= static_cast<Index>(curves_.size())))
            throw Error("curve slide: curve id " + std::to_string(c) + " out of range");
        if (static_cast<std::size_t>(v) >= curve_of_.size()) curve_of_.resize(static_cast<std::size_t>(v) + 1, invalid_index);
        curve_of_[static_cast<std::size_t>(v)] = c;
    }
    /// Curve of v, or invalid_index.
    Index curve_of(Index v) const {
        return v >= 0 && static_cast<std::size_t>(v) < curve_of_.size() ? curve_of_[static_cast<std::size_t>(v)] : invalid_index;
    }
    bool slides(Index v) const { return curve_of(v) != invalid_index; }
    /// Number of sliding vertices.
    Index size() const {
        Index n = 0;
        for (const Index c : curve_of_) n += c != invalid_index ? 1 : 0;
        return n;
    }
    bool empty() const { return size() == 0; }
    const std::vector<Point>& curve(Index c) const { return curves_.at(static_cast<std::size_t>(c)); }

    /// Unit tangent of v's curve at the point closest to x (zero when v does not slide or the segment is degenerate).
    Vec3 tangent(Index v, const Point& x) const {
        const Index c = curve_of(v);
        if (c == invalid_index) return Vec3::Zero();
        const std::vector<Point>& p = curves_[static_cast<std::size_t>(c)];
        const CurvePoint cp = closest_point_on_polyline(x, std::span<const Point>(p));
        const std::size_t i = static_cast<std::size_t>(cp.segment);
        Vec3 d = p[i + 1] - p[i];
        const double l = d.norm();
        return l > 0 ? Vec3(d / l) : Vec3::Zero();
    }
    /// The move d from x restricted to the curve's tangent at x.
    Vec3 along(Index v, const Point& x, const Vec3& d) const {
        const Vec3 t = tangent(v, x);
        return t * d.dot(t);
    }
    /// Closest point of y on v's curve (y itself when v does not slide).
    Point project(Index v, const Point& y) const {
        const Index c = curve_of(v);
        if (c == invalid_index) return y;
        return closest_point_on_polyline(y, std::span<const Point>(curves_[static_cast<std::size_t>(c)])).point;
    }
    /// The slide of v from x by d: x + along(d), back on the curve.
    Point move(Index v, const Point& x, const Vec3& d) const { return project(v, x + along(v, x, d)); }

private:
    std::vector<std::vector<Point>> curves_;
    std::vector<Index> curve_of_;
};

HEXGEN_NAMESPACE_END
