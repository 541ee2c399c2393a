// hexgen/pipeline/stages/tree_stage.hpp
// TreeStage: the adaptive tree (min level, surface band, error function, thin parts) and its 2:1 balance;
// SurfaceBand, the band criterion; detail::make_policy, the root cells for a target size.
#pragma once
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <memory>
#include <vector>
#include <string>

#include "../../boundary/local_thickness.hpp"
#include "../../core/error.hpp"
#include "../../tree/criteria.hpp"
#include "../../tree/criteria_sharp.hpp"
#include "../../tree/point_halo.hpp"
#include "../../tree/cube_cell.hpp"
#include "../../tree/rhombic_cell.hpp"
#include "../../tree/tree.hpp"
#include "../pipeline_state.hpp"

HEXGEN_NAMESPACE_BEGIN

namespace detail {
/// Finest level for a target edge h given the root edge.
inline int level_for(double root_edge, double h) {
    if (!(h > 0) || !(root_edge > 0)) throw Error("mesh: the target cell size must be > 0");
    const double l = std::ceil(std::log2(root_edge / h) - 1e-9);
    return static_cast<int>(std::clamp(l, 0.0, 20.0));
}
inline double target_size(const MeshOptions& o, double diagonal) {
    if (o.size_abs > 0) return o.size_abs;
    if (!(o.size > 0)) throw Error("mesh: size must be > 0 (relative to the bounding-box diagonal)");
    return o.size * diagonal;
}
template <class P>
P make_policy(const Box& box, const MeshOptions& o, double diagonal, int& level);

template <>
inline CubeCell make_policy<CubeCell>(const Box& box, const MeshOptions& o, double diagonal, int& level) {
    CubeCellOptions co;
    co.max_roots = 27;
    if (o.max_level >= 0) {
        level = o.max_level;
        co.finest_level = level;
        return CubeCell(box, co);
    }
    const double h = target_size(o, diagonal);
    level = level_for(CubeCell(box, co).unit(), h);
    co.finest_level = level;
    for (int it = 0; it < 3; ++it) {  // the margin grows by one finest cell: settle the level
        const int l2 = level_for(CubeCell(box, co).unit(), h);
        if (l2 == level) break;
        level = co.finest_level = l2;
    }
    return CubeCell(box, co);
}
template <>
inline RhombicCell make_policy<RhombicCell>(const Box& box, const MeshOptions& o, double diagonal, int& level) {
    RhombicCellOptions ro;
    RhombicCell p(box, ro);
    if (o.max_level >= 0)
        level = o.max_level;
    else
        level = level_for(std::sqrt(3.0) * p.unit(), target_size(o, diagonal));
    // widen the margin by one finest cell so that the buffer zone never touches the tree's outer boundary
    ro.margin = 0.05 + 2.0 * std::sqrt(3.0) * p.unit() / std::ldexp(1.0, level) / std::max(diagonal, 1e-300);
    return RhombicCell(box, ro);
}
/// World edge of a finest cell of `policy` at `level` (a throw-away tree of its roots).
template <class P>
double finest_edge(const P& policy, int level) {
    TreeOptions to;
    to.max_level = level;
    Tree<P> t(policy, to);
    const auto view = t.view(t.leaves().front());
    return view.size / std::ldexp(1.0, level - view.level);
}
/// The radius below which `fraction` of the surface area lies (area-weighted quantile over the triangles
/// with a finite radius); +inf when the thin triangles cover less than that. A few sliver triangles do not
/// decide the size of the whole band.
inline double thin_radius_quantile(const SurfaceIndex& idx, const std::vector<double>& radius, double fraction) {
    const SurfaceMesh& sm = idx.surface();
    std::vector<std::pair<double, double>> ra;  // (radius, area)
    double total = 0;
    for (std::size_t t = 0; t < sm.triangles.size(); ++t) {
        const auto& tr = sm.triangles[t];
        const double a = 0.5 * (sm.points[tr[1]] - sm.points[tr[0]]).cross(sm.points[tr[2]] - sm.points[tr[0]]).norm();
        total += a;
        if (t < radius.size() && std::isfinite(radius[t])) ra.emplace_back(radius[t], a);
    }
    std::sort(ra.begin(), ra.end());
    double acc = 0;
    for (const auto& [r, a] : ra) {
        acc += a;
        if (acc >= fraction * total) return r;
    }
    return std::numeric_limits<double>::infinity();
}
}  // namespace detail

/// Surface band criterion: split cells below `level` whose centre is within half the cell diagonal of the
/// surface (the surface may cross the cell), or inside the surface within half the diagonal + margin.
/// With level = the finest level and margin a few finest edges, the cells the buffer zone clears and the
/// cells of the core boundary (and their inner neighbours) are all plain finest cubes: the 2-refinement
/// transition templates stay deeper inside, away from the projected boundary.
template <class Field>
struct SurfaceBand {
    const Field* field = nullptr;
    int level = 64;       ///< split cells below this level only
    double margin = 0.0;  ///< world length added to half the diagonal on the inside
    bool test(const CellView& c, double abs_d) const {
        if (c.level >= level) return false;
        const double half = 0.5 * c.diagonal;
        if (abs_d < half) return true;
        if (abs_d >= half + margin) return false;
        return field->signed_distance(c.center) < 0;
    }
    bool operator()(const CellView& c) const { return test(c, std::abs(field->signed_distance(c.center))); }
    const Field* sample_source() const { return field; }
    bool needs_samples(const CellView&, double) const { return false; }
    bool operator()(const CellView& c, const CellSamples& s) const {
        if (s.field != static_cast<const void*>(field)) return (*this)(c);
        return test(c, s.centre);
    }
};

/// Builds and refines the tree: every cell to min_level, cells the surface may cross to finest-1, and to the
/// finest level where the error function exceeds error_tol; then strong (vertex) 2:1 balance.
struct TreeStage {
    /// Cells of the surface band go to finest level - this (>= 0). Default 0: the band is uniform at the
    /// finest level, so the core boundary is made of plain cubes (no transition template gets projected).
    int near_surface_offset = 0;
    // band width and thin-part refinement: MeshOptions::band_margin, MeshOptions::thin_levels
    static const char* name() { return "tree"; }
    static MeshStage completes() { return MeshStage::tree; }
    static bool is_prefix() { return false; }
    template <class State>
    void run(State& s, StageReport& st) const {
        using Policy = typename State::policy_type;
        const SurfaceIndex& idx = *s.index;
        const Box box = idx.bounding_box();
        const double diag = idx.diagonal();
        if (!(diag > 0)) throw Error("mesh: the surface has an empty bounding box");
        int level = 0;
        Policy policy = detail::make_policy<Policy>(box, s.options, diag, level);
        if (level > 20) throw Error("mesh: max_level " + std::to_string(level) + " is too deep (at most 20)");
        const int base_level = level;
        const double base_size = detail::finest_edge(policy, level);
        // thin parts: local thickness per triangle (inner medial radius)
        const int max_extra = s.options.thin_parts ? std::clamp(s.options.thin_max_levels, 0, std::max(0, 20 - level)) : 0;
        const double across = std::max(1.0, s.options.thin_cells_across);
        LocalThickness thick;
        int extra = 0;
        if (max_extra > 0) {
            LocalThicknessOptions lo;
            lo.threads = s.options.threads;
            // only parts thinner than thin_cells_across finest cells matter: balls start at that size (small
            // balls keep the closest-point queries local: 268k-triangle igea in about a second)
            lo.initial_radius = 0.5 * across * base_size * 1.05;
            thick = local_thickness(idx, lo);
            s.report.thin_triangles = thick.thin_triangles;
            s.report.min_thickness = std::isfinite(thick.min_radius) ? 2 * thick.min_radius : 0.0;
            if (!s.options.thin_local) {
                const double r = detail::thin_radius_quantile(idx, thick.radius, 0.002);
                while (extra < max_extra && std::isfinite(r) && across * base_size / std::ldexp(1.0, extra) > 2 * r) ++extra;
                if (extra > 0) {  // the whole surface band one or more levels finer
                    MeshOptions o2 = s.options;
                    o2.max_level = level + extra;
                    policy = detail::make_policy<Policy>(box, o2, diag, level);
                }
            }
        }
        // forced uniform levels (the topology retry): the whole band that much finer, thin parts or not
        const int forced = std::clamp(s.options.thin_min_levels, 0, std::max(0, std::min(6, 20 - base_level)));
        if (forced > extra && !s.options.thin_local) {
            extra = forced;
            MeshOptions o2 = s.options;
            o2.max_level = base_level + extra;
            policy = detail::make_policy<Policy>(box, o2, diag, level);
        }
        s.report.thin_extra_levels = extra;
        const int thin_level = std::min(20, level + std::max(0, s.options.thin_levels));
        const int part_level = s.options.thin_local ? std::min(20, level + max_extra) : level;
        // local refinement around MeshOptions::refine_points (the topology retry): that many levels finer
        const int point_level = s.options.refine_points.empty() ? level
                                                                : std::min(20, level + std::clamp(s.options.refine_levels, 0, 6));
        // sharp convex corners and creases (tree/criteria_sharp.hpp): that many levels finer around them
        const int sharp_level = std::min(20, level + std::clamp(s.options.sharp_levels, 0, 4));
        TreeOptions to;
        to.max_level = std::max({thin_level, part_level, point_level, sharp_level});
        to.max_cells = s.options.max_cells;
        to.progress = s.options.progress;
        to.threads = s.options.threads;
        s.tree = std::make_unique<Tree<Policy>>(std::move(policy), to);
        auto& tree = *s.tree;
        s.report.finest_level = level;
        {
            const auto& leaf0 = tree.leaves().front();
            const auto view = tree.view(leaf0);
            s.report.finest_size = view.size / std::ldexp(1.0, level - view.level);
        }
        const int min_level = std::clamp(s.options.min_level, 0, level);
        ErrorFunctionOptions eo;
        eo.tolerance = s.options.error_tol;
        eo.max_level = level;
        const int near_level = std::max(min_level, level - std::max(0, near_surface_offset));
        const SurfaceBand<SurfaceIndex> band{&idx, near_level, std::max(0.0, s.options.band_margin) * s.report.finest_size};
        // local thin-part refinement (thin_local): an index over the thin triangles only
        std::vector<double> thin_radius;
        std::unique_ptr<SurfaceIndex> thin_index;
        if (part_level > level && thick.thin_triangles > 0) {
            SurfaceMesh sub;
            sub.points = idx.surface().points;
            for (std::size_t t = 0; t < thick.radius.size(); ++t)
                if (std::isfinite(thick.radius[t]) && thick.radius[t] * 2.0 < across * s.report.finest_size) {
                    sub.triangles.push_back(idx.surface().triangles[t]);
                    thin_radius.push_back(thick.radius[t]);
                }
            if (!sub.triangles.empty())
                thin_index = std::make_unique<SurfaceIndex>(sub, SurfaceIndexOptions{.repair_orientation = false, .threads = s.options.threads});
        }
        const bool parts = thin_index != nullptr;
        ThinPart<SurfaceIndex> tp{&idx, thin_index.get(), &thin_radius, part_level, across,
                                  std::max(0.0, s.options.thin_halo) * s.report.finest_size};
        tp.inner_margin = std::max(0.0, s.options.thin_inner_margin);
        const bool folds = thin_level > level;
        const bool err = near_level < level;  // else the band already takes every cell the surface may cross
        const auto tf = thin_feature(idx, thin_level, 4);
        const auto ef = error_function(idx, eo);
        const MinLevel ml{min_level};
        PointGrid point_grid;
        PointHalo ph;
        if (point_level > level) {
            const double radius = std::max(0.0, s.options.refine_radius) * s.report.finest_size;
            const double bucket = std::max(radius, s.report.finest_size);
            point_grid = PointGrid(thin_points(s.options.refine_points, 0.25 * bucket), bucket);
            ph = PointHalo{&point_grid, point_level, radius};
        }
        PointGrid sharp_grid;
        SharpHalo sh;
        if (sharp_level > level) {
            const double fine = s.report.finest_size / std::ldexp(1.0, sharp_level - level);
            SharpPointOptions so;
            so.corner_defect = s.options.sharp_corner_defect;
            so.crease_angle = s.options.sharp_crease_angle;
            so.spacing = 0.5 * fine;
            so.concave = s.options.sharp_concave;
            auto pts = thin_points(sharp_points(idx.surface(), so), 0.5 * fine);
            s.report.sharp_points = pts.size();
            sharp_grid = PointGrid(std::move(pts), s.report.finest_size);
            sh = SharpHalo{&sharp_grid, level, sharp_level, std::max(0.0, s.options.sharp_radius)};
        }
        if (parts && folds)
            err ? tree.refine(any_of(ml, band, ef, tp, tf, ph, sh)) : tree.refine(any_of(ml, band, tp, tf, ph, sh));
        else if (parts)
            err ? tree.refine(any_of(ml, band, ef, tp, ph, sh)) : tree.refine(any_of(ml, band, tp, ph, sh));
        else if (folds)
            tree.refine(any_of(ml, band, ef, tf, ph, sh));
        else if (err)
            tree.refine(any_of(ml, band, ef, ph, sh));
        else
            tree.refine(any_of(ml, band, ph, sh));
        tree.balance(Connect::Vertex);
        st.cells = tree.num_leaves();
        if (s.options.stop_after == MeshStage::tree) {
            s.mesh = to_hex_mesh(tree);
            compute_boundary(s.mesh);
        }
    }
};

HEXGEN_NAMESPACE_END
