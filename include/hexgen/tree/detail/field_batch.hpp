// hexgen/tree/detail/field_batch.hpp
// Batch distance evaluation for Tree::refine's sample cache: unsigned distances, signed distances and signs
// of many points of a distance field, on the caller's threads, with results independent of the thread count.
//
// Inputs: a field (see DistanceField in criteria.hpp), points, a thread count. Output: one value per point.
// The points are cut into fixed chunks of `chunk` points, in input order; chunks run in parallel and each
// chunk is one single-threaded batch call of the field when it has one (SurfaceIndex::closest_points /
// signed_distances: Morton-ordered, warm-started), else a loop of point queries. A chunk's result depends
// only on its points, so the output is the same on any thread count.
//   unsigned:  closest_points(span, span<CP>, 1) > unsigned_distance(p) > |signed_distance(p)|
//   signed:    signed_distances(span, span<double>, 1) > signed_distance(p)
//   with |grad|: signed_distance(p, g) (fields without unit gradient)
//   sign only: inside(p) (then value = -|d| inside) > signed_distance(p) (recomputed)
#pragma once
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <span>
#include <type_traits>
#include <utility>

#include "../../core/parallel.hpp"
#include "../../core/types.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail {

inline constexpr std::size_t field_batch_chunk = 8192;

template <class Field>
using closest_point_t = std::decay_t<decltype(std::declval<const Field&>().closest_point(std::declval<const Point&>()))>;

template <class Field>
concept BatchClosestField = requires(const Field& f, std::span<const Point> in) {
    f.closest_point(std::declval<const Point&>()).distance;
    f.closest_points(in, std::declval<std::span<closest_point_t<Field>>>(), 1);
};
template <class Field>
concept BatchSignedField = requires(const Field& f, std::span<const Point> in, std::span<double> out) {
    f.signed_distances(in, out, 1);
};
template <class Field>
concept InsideField = requires(const Field& f, const Point& p) {
    { f.inside(p) } -> std::convertible_to<bool>;
};

template <class Body>
void for_each_chunk(std::size_t n, int threads, Body&& body) {
    const std::size_t chunks = (n + field_batch_chunk - 1) / field_batch_chunk;
    parallel_for(chunks, threads, [&](std::size_t c) {
        const std::size_t lo = c * field_batch_chunk, hi = std::min(n, lo + field_batch_chunk);
        body(lo, hi);
    }, 1);
}

/// out[i] = |f(in[i])|.
template <class Field>
void batch_unsigned(const Field& f, std::span<const Point> in, std::span<double> out, int threads) {
    for_each_chunk(in.size(), threads, [&](std::size_t lo, std::size_t hi) {
        if constexpr (BatchClosestField<Field>) {
            std::vector<closest_point_t<Field>> cp(hi - lo);
            f.closest_points(in.subspan(lo, hi - lo), std::span<closest_point_t<Field>>(cp), 1);
            for (std::size_t i = lo; i < hi; ++i) out[i] = cp[i - lo].distance;
        } else if constexpr (requires { { f.unsigned_distance(in[0]) } -> std::convertible_to<double>; }) {
            for (std::size_t i = lo; i < hi; ++i) out[i] = f.unsigned_distance(in[i]);
        } else {
            for (std::size_t i = lo; i < hi; ++i) out[i] = std::abs(f.signed_distance(in[i]));
        }
    });
}

/// out[i] = f(in[i]) (signed).
template <class Field>
void batch_signed(const Field& f, std::span<const Point> in, std::span<double> out, int threads) {
    for_each_chunk(in.size(), threads, [&](std::size_t lo, std::size_t hi) {
        if constexpr (BatchSignedField<Field>) {
            f.signed_distances(in.subspan(lo, hi - lo), out.subspan(lo, hi - lo), 1);
        } else {
            for (std::size_t i = lo; i < hi; ++i) out[i] = f.signed_distance(in[i]);
        }
    });
}

/// out[i] = f(in[i]), grad[i] = |grad f(in[i])| (point queries with gradient).
template <class Field>
void batch_signed_gradient(const Field& f, std::span<const Point> in, std::span<double> out, std::span<double> grad,
                           int threads) {
    for_each_chunk(in.size(), threads, [&](std::size_t lo, std::size_t hi) {
        Eigen::Vector3d g;
        for (std::size_t i = lo; i < hi; ++i) {
            out[i] = f.signed_distance(in[i], g);
            grad[i] = g.norm();
        }
    });
}

/// io[i] holds |f(in[i])| on entry and f(in[i]) on exit (the sign only is computed when the field can).
template <class Field>
void batch_sign(const Field& f, std::span<const Point> in, std::span<double> io, int threads) {
    for_each_chunk(in.size(), threads, [&](std::size_t lo, std::size_t hi) {
        if constexpr (InsideField<Field>) {
            for (std::size_t i = lo; i < hi; ++i) io[i] = f.inside(in[i]) ? -std::abs(io[i]) : std::abs(io[i]);
        } else {
            for (std::size_t i = lo; i < hi; ++i) io[i] = f.signed_distance(in[i]);
        }
    });
}

}  // namespace detail
HEXGEN_NAMESPACE_END
