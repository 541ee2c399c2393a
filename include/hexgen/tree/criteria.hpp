// hexgen/tree/criteria.hpp
// Refinement criteria for Tree::refine: small functors `bool operator()(const CellView&) const` (true = split
// the cell), combinators any_of / all_of, and the type-erased AnyCriterion for run-time configuration.
//
// Distance criteria are templates over a "field": any type with
//   double signed_distance(const Point&) const                       (negative inside)
//   double signed_distance(const Point&, Eigen::Vector3d& grad) const
// such as hexgen::SurfaceIndex (geometry/surface_index.hpp) or an analytic test field. The field is held by
// pointer: it must outlive the criterion. Every criterion is const and thread-safe if the field is.
//
// Criteria:
//   ErrorFunction   the paper's feature-sensitive error: at the 19 non-corner points of the 27 (12 edge
//                   midpoints, 6 face centres, the centre) sum |trilinear(corner distances) - f(P)| / |grad f(P)|;
//                   split while the sum > tolerance * cell diagonal (ErrorScale::Cell, default: curvature-
//                   adaptive, independent of the model size) or > tolerance * reference_length
//                   (ErrorScale::Absolute). Only cells with |f(centre)| <= band * diagonal are considered (default
//                   band 0.5: the cells the surface may cross; band <= 0: every cell, as in the paper). The band
//                   test uses the field's unsigned_distance when it has one (cheaper than the signed one).
//   NearSurface     |f(centre)| < half the cell diagonal (the surface may cross the cell), below a level.
//   ThinFeature     the surface comes back inside the cell: a main diagonal sampled at `samples` intervals
//                   changes sign twice or more, or two opposite corners on the same side with
//                   |f(a)|+|f(b)| < |a-b| have nearly opposite gradients (dot < -0.5); below a level.
//   ThinPart        cell edge > 2 r / cells_across near a thin part (r: per-triangle medial radius), below a level.
//   MinLevel        level < n (refine everything down to n).   MaxLevel: level < n (use with all_of as a cap).
//   InBox / InSphere  the cell's bounding box meets the region, below the region's level.
//   SizeField       cell size > size(centre) for a user callable point -> target edge length.
// Any callable with the signature is a criterion too (concept Criterion in cell_view.hpp).
//
// Sampled evaluation: ErrorFunction, NearSurface, ThinFeature and any_of / all_of of them model
// SampledCriterion (cell_view.hpp): Tree::refine evaluates |f(centre)| of every candidate and, for the cells
// whose needs_samples() says so (ErrorFunction: inside the band), the 27 stencil values, as cached batches, and
// passes them as CellSamples; the criteria then make no point queries of their own (ErrorFunction needs the
// gradient norm too: 1 for fields with unit_gradient_field<F> true, such as SurfaceIndex, else the tree
// evaluates it with the value). Called as c(view) they query the field themselves, as before.
#pragma once
#include <algorithm>
#include <cmath>
#include <memory>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "../core/types.hpp"
#include "cell_view.hpp"

HEXGEN_NAMESPACE_BEGIN

/// A field of signed distances (see the header comment).
template <class F>
concept DistanceField = requires(const F& f, const Point& p, Eigen::Vector3d& g) {
    { f.signed_distance(p) } -> std::convertible_to<double>;
    { f.signed_distance(p, g) } -> std::convertible_to<double>;
};

enum class ErrorScale { Cell, Absolute };

struct ErrorFunctionOptions {
    double tolerance = 0.05;          ///< split while error > tolerance * scale length; default 0.05
    ErrorScale scale = ErrorScale::Cell;  ///< Cell: scale = cell diagonal; Absolute: scale = reference_length
    double reference_length = 1.0;    ///< the length for ErrorScale::Absolute (e.g. the model's diagonal)
    double band = 0.5;                ///< only cells with |f(centre)| <= band * diagonal; <= 0: all cells
    int max_level = 64;               ///< never split cells at level >= max_level; default 64 (the tree caps anyway)
};

namespace detail {
/// |f(p)|: the field's unsigned_distance when it has one (no inside/outside test), else |signed_distance|.
template <class Field>
double abs_distance(const Field& f, const Point& p) {
    if constexpr (requires { { f.unsigned_distance(p) } -> std::convertible_to<double>; })
        return f.unsigned_distance(p);
    else
        return std::abs(f.signed_distance(p));
}
/// Parametric coordinates (in halves) of the 19 non-corner points of the 27-point stencil, centre first.
inline constexpr int stencil19[19][3] = {
    {1, 1, 1},                                                                   // centre
    {1, 1, 0}, {1, 1, 2}, {1, 0, 1}, {1, 2, 1}, {0, 1, 1}, {2, 1, 1},            // face centres
    {1, 0, 0}, {2, 1, 0}, {1, 2, 0}, {0, 1, 0}, {1, 0, 2}, {2, 1, 2}, {1, 2, 2}, {0, 1, 2},  // edge midpoints
    {0, 0, 1}, {2, 0, 1}, {2, 2, 1}, {0, 2, 1}};
}  // namespace detail

template <class Field>
struct ErrorFunction {
    const Field* field = nullptr;
    ErrorFunctionOptions options{};

    /// The error sum of a cell (without the band test).
    double error(const CellView& c) const {
        std::array<double, 8> fc;
        for (int i = 0; i < 8; ++i) fc[i] = field->signed_distance(c.corners[i]);
        double sum = 0;
        Eigen::Vector3d g;
        for (const auto& s : detail::stencil19) {
            const double u = 0.5 * s[0], v = 0.5 * s[1], w = 0.5 * s[2];
            const double f = field->signed_distance(c.at(u, v, w), g);
            const double gn = std::max(g.norm(), 1e-12);
            sum += std::abs(CellView::interpolate(fc, u, v, w) - f) / gn;
        }
        return sum;
    }
    /// The error sum from tree-evaluated samples (s.full).
    double error(const CellView& c, const CellSamples& s) const {
        const std::array<double, 8> fc = s.corner_values();
        double sum = 0;
        for (const auto& st : detail::stencil19) {
            const double u = 0.5 * st[0], v = 0.5 * st[1], w = 0.5 * st[2];
            const int q = CellSamples::index(st[0], st[1], st[2]);
            const double f = s.value[q];
            const double gn = std::max(s.grad_norm[q], 1e-12);
            sum += std::abs(CellView::interpolate(fc, u, v, w) - f) / gn;
        }
        return sum;
    }
    bool operator()(const CellView& c) const {
        if (c.level >= options.max_level) return false;
        if (options.band > 0 && detail::abs_distance(*field, c.center) > options.band * c.diagonal) return false;
        const double scale = options.scale == ErrorScale::Cell ? c.diagonal : options.reference_length;
        return error(c) > options.tolerance * scale;
    }
    // SampledCriterion
    const Field* sample_source() const { return field; }
    bool needs_samples(const CellView& c, double abs_centre) const {
        return c.level < options.max_level && (options.band <= 0 || abs_centre <= options.band * c.diagonal);
    }
    bool operator()(const CellView& c, const CellSamples& s) const {
        if (s.field != static_cast<const void*>(field)) return (*this)(c);
        if (c.level >= options.max_level) return false;
        if (options.band > 0 && s.centre > options.band * c.diagonal) return false;
        const double scale = options.scale == ErrorScale::Cell ? c.diagonal : options.reference_length;
        return (s.full ? error(c, s) : error(c)) > options.tolerance * scale;
    }
};
template <class Field>
ErrorFunction<Field> error_function(const Field& field, ErrorFunctionOptions options = {}) {
    return ErrorFunction<Field>{&field, options};
}

template <class Field>
struct NearSurface {
    const Field* field = nullptr;
    int level = 64;  ///< split cells below this level only
    bool operator()(const CellView& c) const {
        return c.level < level && detail::abs_distance(*field, c.center) < 0.5 * c.diagonal;
    }
    // SampledCriterion: uses |f(centre)| only
    const Field* sample_source() const { return field; }
    bool needs_samples(const CellView&, double) const { return false; }
    bool operator()(const CellView& c, const CellSamples& s) const {
        if (s.field != static_cast<const void*>(field)) return (*this)(c);
        return c.level < level && s.centre < 0.5 * c.diagonal;
    }
};
template <class Field>
NearSurface<Field> near_surface(const Field& field, int level) {
    return NearSurface<Field>{&field, level};
}

template <class Field>
struct ThinFeature {
    const Field* field = nullptr;
    int level = 64;    ///< split cells below this level only
    int samples = 8;   ///< intervals per main diagonal
    bool operator()(const CellView& c) const {
        if (c.level >= level) return false;
        // only cells near the surface can hold a thin feature
        if (detail::abs_distance(*field, c.center) > c.diagonal) return false;
        return near_cell(c);
    }
    // SampledCriterion: the tree's |f(centre)| replaces the early-out query; the diagonal tests query the field
    const Field* sample_source() const { return field; }
    bool needs_samples(const CellView&, double) const { return false; }
    bool operator()(const CellView& c, const CellSamples& s) const {
        if (s.field != static_cast<const void*>(field)) return (*this)(c);
        if (c.level >= level || s.centre > c.diagonal) return false;
        return near_cell(c);
    }
    /// The test after the band early-out.
    bool near_cell(const CellView& c) const {
        static constexpr int opposite[4][2] = {{0, 6}, {1, 7}, {2, 4}, {3, 5}};
        std::array<double, 8> fc;
        std::array<Eigen::Vector3d, 8> gc;
        for (int i = 0; i < 8; ++i) fc[i] = field->signed_distance(c.corners[i], gc[i]);
        for (const auto& d : opposite) {
            const Point& a = c.corners[d[0]];
            const Point& b = c.corners[d[1]];
            int changes = 0;
            double prev = fc[d[0]];
            for (int s = 1; s <= samples; ++s) {
                const double f = s == samples ? fc[d[1]] : field->signed_distance(a + (b - a) * (double(s) / samples));
                if ((f < 0) != (prev < 0)) ++changes;
                prev = f;
            }
            if (changes >= 2) return true;
            const bool same_side = (fc[d[0]] < 0) == (fc[d[1]] < 0);
            if (same_side && std::abs(fc[d[0]]) + std::abs(fc[d[1]]) < (b - a).norm()) {
                const double na = gc[d[0]].norm(), nb = gc[d[1]].norm();
                if (na > 1e-12 && nb > 1e-12 && gc[d[0]].dot(gc[d[1]]) < -0.5 * na * nb) return true;
            }
        }
        return false;
    }
};
template <class Field>
ThinFeature<Field> thin_feature(const Field& field, int level, int samples = 8) {
    return ThinFeature<Field>{&field, level, samples};
}

/// Thin-part sizing: split a cell near the surface while its edge exceeds 2 r / cells_across, r the local
/// inner medial radius (half the local thickness) of the nearest thin triangle, when that triangle is within
/// halo of the cell's own distance to the surface (so the refined zone reaches `halo` beyond the thin part
/// along the surface, and the level change sits on the thicker part next to it), below `level`.
/// `thin` is a field over the thin triangles only (closest_point(p) -> .triangle, .distance) and radius[t]
/// the radius of its triangle t (e.g. from boundary/local_thickness.hpp). Cells farther than `reach` cell
/// diagonals from the surface are left alone. Sampled: the tree's |f(centre)| replaces the band query.
template <class Field>
struct ThinPart {
    const Field* field = nullptr;                 ///< the whole surface (band test)
    const Field* thin = nullptr;                  ///< the thin triangles only
    const std::vector<double>* radius = nullptr;  ///< per triangle of `thin`
    int level = 64;             ///< split cells below this level only
    double cells_across = 4.0;  ///< cells wanted across a thin part (its thickness is 2 r). Default 4.
    double halo = 0.0;          ///< reach of the refinement beyond the thin triangles (world). Default 0.
    double reach = 1.0;         ///< only cells with |f(centre)| <= reach x diagonal. Default 1.
    /// Inside the surface the refined zone also takes cells whose centre is within half the diagonal +
    /// inner_margin x (the cell's edge / 2) of the surface: a band of about inner_margin cells of the new
    /// level below the surface, so the level change towards the coarser interior stays that deep inside
    /// the core instead of at the core boundary. Default 0 (only `reach`).
    double inner_margin = 0.0;
    /// The cell is close enough to the surface to be considered (reach, or inside within the inner margin).
    bool in_band(const CellView& c, double abs_d) const {
        if (abs_d <= reach * c.diagonal) return true;
        if (!(inner_margin > 0) || abs_d > 0.5 * c.diagonal + 0.5 * inner_margin * c.size) return false;
        return field->signed_distance(c.center) < 0;
    }
    bool decide(const CellView& c, double abs_d) const {
        const auto cp = thin->closest_point(c.center);
        if (cp.triangle < 0 || static_cast<std::size_t>(cp.triangle) >= radius->size()) return false;
        if (cp.distance > abs_d + halo + 0.5 * c.diagonal) return false;
        const double r = (*radius)[static_cast<std::size_t>(cp.triangle)];
        return std::isfinite(r) && c.size * cells_across > 2.0 * r;
    }
    bool operator()(const CellView& c) const {
        if (c.level >= level || radius == nullptr || thin == nullptr) return false;
        const double d = detail::abs_distance(*field, c.center);
        if (!in_band(c, d)) return false;
        return decide(c, d);
    }
    const Field* sample_source() const { return field; }
    bool needs_samples(const CellView&, double) const { return false; }
    bool operator()(const CellView& c, const CellSamples& s) const {
        if (s.field != static_cast<const void*>(field)) return (*this)(c);
        if (c.level >= level || radius == nullptr || thin == nullptr || !in_band(c, s.centre)) return false;
        return decide(c, s.centre);
    }
};

struct MinLevel {
    int level = 0;
    bool operator()(const CellView& c) const { return c.level < level; }
};
struct MaxLevel {
    int level = 64;
    bool operator()(const CellView& c) const { return c.level < level; }
};

namespace detail {
inline Box cell_box(const CellView& c) {
    Box b;
    for (const Point& p : c.corners) b.extend(p);
    return b;
}
}  // namespace detail

struct InBox {
    Box box;
    int level = 0;  ///< refine cells meeting the box down to this level
    bool operator()(const CellView& c) const {
        if (c.level >= level) return false;
        const Box b = detail::cell_box(c);
        return (b.lo.array() <= box.hi.array()).all() && (box.lo.array() <= b.hi.array()).all();
    }
};
struct InSphere {
    Point center = Point::Zero();
    double radius = 0;
    int level = 0;  ///< refine cells meeting the ball down to this level
    bool operator()(const CellView& c) const {
        if (c.level >= level) return false;
        const Box b = detail::cell_box(c);
        const Point q = center.cwiseMax(b.lo).cwiseMin(b.hi);
        return (q - center).squaredNorm() <= radius * radius;
    }
};

template <class SizeFn>
struct SizeField {
    SizeFn size;  ///< Point -> target edge length (world units)
    bool operator()(const CellView& c) const { return c.size > size(c.center); }
};
template <class SizeFn>
SizeField<SizeFn> size_field(SizeFn f) {
    return SizeField<SizeFn>{std::move(f)};
}

namespace detail {
template <class C>
concept HasSampleSource = requires(const C& c) { c.sample_source(); };
/// sample_source() of the first part that has one.
template <std::size_t I, class Tuple>
auto first_sample_source(const Tuple& t) {
    using P = std::tuple_element_t<I, Tuple>;
    if constexpr (HasSampleSource<P>)
        return std::get<I>(t).sample_source();
    else
        return first_sample_source<I + 1>(t);
}
template <class P>
bool part_needs_samples(const P& p, const CellView& v, double d, const void* source) {
    if constexpr (SampledCriterion<P>)
        return static_cast<const void*>(p.sample_source()) == source && p.needs_samples(v, d);
    else
        return false;
}
template <class P>
bool part_eval(const P& p, const CellView& v, const CellSamples& s) {
    if constexpr (SampledCriterion<P>)
        return static_cast<bool>(p(v, s));
    else
        return static_cast<bool>(p(v));
}
}  // namespace detail

/// True if any criterion says split (short-circuit, left to right). Sampled if any part is (the first
/// sampled part's field is the one the tree samples).
template <class... Cs>
struct AnyOf {
    std::tuple<Cs...> parts;
    bool operator()(const CellView& c) const {
        return std::apply([&](const auto&... p) { return (static_cast<bool>(p(c)) || ...); }, parts);
    }
    auto sample_source() const
        requires(detail::HasSampleSource<Cs> || ...)
    {
        return detail::first_sample_source<0>(parts);
    }
    bool needs_samples(const CellView& c, double d) const
        requires(detail::HasSampleSource<Cs> || ...)
    {
        const void* src = sample_source();
        return std::apply([&](const auto&... p) { return (detail::part_needs_samples(p, c, d, src) || ...); }, parts);
    }
    bool operator()(const CellView& c, const CellSamples& s) const {
        return std::apply([&](const auto&... p) { return (detail::part_eval(p, c, s) || ...); }, parts);
    }
};
/// True if every criterion says split (short-circuit, left to right). Sampled if any part is.
template <class... Cs>
struct AllOf {
    std::tuple<Cs...> parts;
    bool operator()(const CellView& c) const {
        return std::apply([&](const auto&... p) { return (static_cast<bool>(p(c)) && ...); }, parts);
    }
    auto sample_source() const
        requires(detail::HasSampleSource<Cs> || ...)
    {
        return detail::first_sample_source<0>(parts);
    }
    bool needs_samples(const CellView& c, double d) const
        requires(detail::HasSampleSource<Cs> || ...)
    {
        const void* src = sample_source();
        return std::apply([&](const auto&... p) { return (detail::part_needs_samples(p, c, d, src) || ...); }, parts);
    }
    bool operator()(const CellView& c, const CellSamples& s) const {
        return std::apply([&](const auto&... p) { return (detail::part_eval(p, c, s) && ...); }, parts);
    }
};
template <class... Cs>
    requires(Criterion<Cs> && ...)
AnyOf<std::decay_t<Cs>...> any_of(Cs&&... cs) {
    return AnyOf<std::decay_t<Cs>...>{std::tuple<std::decay_t<Cs>...>(std::forward<Cs>(cs)...)};
}
template <class... Cs>
    requires(Criterion<Cs> && ...)
AllOf<std::decay_t<Cs>...> all_of(Cs&&... cs) {
    return AllOf<std::decay_t<Cs>...>{std::tuple<std::decay_t<Cs>...>(std::forward<Cs>(cs)...)};
}

/// Type-erased criterion (copyable, shares the wrapped functor) for run-time configuration. An empty
/// AnyCriterion never splits.
class AnyCriterion {
public:
    AnyCriterion() = default;
    template <class C>
        requires(Criterion<C> && !std::is_same_v<std::decay_t<C>, AnyCriterion>)
    AnyCriterion(C c) : impl_(std::make_shared<Model<C>>(std::move(c))) {}
    bool operator()(const CellView& v) const { return impl_ && impl_->eval(v); }
    explicit operator bool() const { return static_cast<bool>(impl_); }

private:
    struct Concept {
        virtual ~Concept() = default;
        virtual bool eval(const CellView&) const = 0;
    };
    template <class C>
    struct Model final : Concept {
        explicit Model(C c) : c_(std::move(c)) {}
        bool eval(const CellView& v) const override { return static_cast<bool>(c_(v)); }
        C c_;
    };
    std::shared_ptr<const Concept> impl_;
};

HEXGEN_NAMESPACE_END
