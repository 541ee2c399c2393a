// hexgen/core/types.hpp
// Basic vocabulary: the index type, points and small fixed-size index tuples.
//
// Index is a documented typedef (32-bit signed): meshes up to 2^31-1 points or cells, with
// invalid_index (-1) as the "none" sentinel. Point is Eigen::Vector3d (24 bytes, no alignment
// requirement, so std::vector<Point> needs no aligned allocator).
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <limits>

#include "config.hpp"

HEXGEN_NAMESPACE_BEGIN

using Index = std::int32_t;
inline constexpr Index invalid_index = -1;

using Point = Eigen::Vector3d;
using Vec3 = Eigen::Vector3d;

using Tri = std::array<Index, 3>;
using Quad = std::array<Index, 4>;
using Hex = std::array<Index, 8>;

/// Axis-aligned bounding box.
struct Box {
    Point lo = Point::Constant(std::numeric_limits<double>::infinity());
    Point hi = Point::Constant(-std::numeric_limits<double>::infinity());
    void extend(const Point& p) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    bool empty() const { return !(lo.array() <= hi.array()).all(); }
    double diagonal() const { return empty() ? 0.0 : (hi - lo).norm(); }
    Point center() const { return 0.5 * (lo + hi); }
};

HEXGEN_NAMESPACE_END
