// hexgen/pipeline/mesh.hpp
// The whole mesher: a closed triangle surface in, an adaptive conforming all-hex mesh out.
//
//   MeshResult mesh(const SurfaceMesh&, const MeshOptions& = {})      throws hexgen::Error on failure
//   MeshResult try_mesh(const SurfaceMesh&, const MeshOptions& = {})  never throws for a meshing failure:
//                                                                      result.report.ok / .message say why
// MeshResult { HexMesh mesh; MeshReport report; } (report.hpp). Stages, each timed in report.stages:
//   index    SurfaceIndex of the input (orientation repair, winding-number inside test), diagnostics
//   tree     Tree<CubeCell> or Tree<RhombicCell>: refine (min level, near-surface, error function), 2:1 balance
//   conform  hanging-node removal (2-refinement or 3-refinement policy): a conforming hex mesh
//   core     buffer-zone clearance (boundary/buffer_zone.hpp)
//   buffer   projection onto the surface and buffer layers (boundary/buffer_layer.hpp)
//   smooth   quality improvement (quality/improve.hpp), when MeshOptions::smoothing
//   snap     boundary vertices left off the surface are moved onto it where the hexes allow
// MeshOptions::stop_after ends the run after tree, conform, core or final (all stages).
// Bad input: open, self-intersecting or inconsistently oriented surfaces are meshed where the winding
// number says "inside", with a warning in the report; a surface that encloses nothing or an exceeded cell
// budget is an error.
//
// The same pipeline from stage objects, for users who want control (each stage is a small object with
// name(), completes() and run(state, stage_report); the Pipeline runs them in order, times them, and stops
// at the first failure or after the stage that completes options.stop_after):
//
//   using namespace hexgen;
//   Pipeline<CubeCell, IndexStage, TreeStage, ConformStage<TwoRefinement>, CoreStage, BufferStage, SmoothStage,
//            SnapStage> p;
//   // or with stage settings: Pipeline<...> p{IndexStage{.self_intersections = false}, TreeStage{}, ...};
//   MeshResult r = p.run(surface, options);             // r.report.ok, r.report.stages[i].seconds ...
//   // swap a stage: e.g. TreeStage{.criterion_level_offset = 0} or a stage of your own with the same members.
#pragma once
#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include "../boundary/buffer_layer.hpp"
#include "../boundary/buffer_zone.hpp"
#include "../boundary/surface_topology.hpp"
#include "../conform/conform.hpp"
#include "../conform/validate.hpp"
#include "../core/error.hpp"
#include "../core/hex_mesh.hpp"
#include "../core/surface_mesh.hpp"
#include "../geometry/surface_diagnostics.hpp"
#include "../geometry/surface_index.hpp"
#include "../quality/improve.hpp"
#include "../quality/quality_summary.hpp"
#include "../quality/untangle.hpp"
#include "../tree/criteria.hpp"
#include "../tree/cube_cell.hpp"
#include "../tree/rhombic_cell.hpp"
#include "../tree/tree.hpp"
#include "options.hpp"
#include "report.hpp"

#if __has_include("../conform/two_refinement.hpp")
#include "../conform/two_refinement.hpp"
#define HEXGEN_PIPELINE_HAS_TWO_REFINEMENT 1
#endif
#if __has_include("../conform/three_refinement.hpp")
#include "../conform/three_refinement.hpp"
#define HEXGEN_PIPELINE_HAS_THREE_REFINEMENT 1
#endif

HEXGEN_NAMESPACE_BEGIN

struct MeshResult {
    HexMesh mesh;
    MeshReport report;
};

/// What the stages share. CellPolicyT is CubeCell or RhombicCell.
template <class CellPolicyT>
struct PipelineState {
    using policy_type = CellPolicyT;
    const SurfaceMesh* surface = nullptr;
    MeshOptions options;
    std::unique_ptr<SurfaceIndex> index;
    std::unique_ptr<Tree<CellPolicyT>> tree;
    HexMesh mesh;
    MeshReport report;
};

/// Conform policy that makes any balanced tree conforming by refining every leaf to the finest level
/// (a uniform grid is conforming). Exact but not adaptive: a fallback, and a reference in tests.
struct UniformRefinement {
    template <class TreeT>
    static HexMesh run(TreeT& tree, const ConformOptions&, ConformReport& report) {
        int finest = 0;
        for (const auto& c : tree.leaves()) finest = std::max<int>(finest, c.level);
        tree.refine_uniform(finest);
        report.policy = "uniform";
        report.leaves = static_cast<std::int64_t>(tree.num_leaves());
        HexMesh m = to_hex_mesh(tree);
        compute_boundary(m);
        report.hexes_out = m.num_hexes();
        report.vertices_out = m.num_points();
        return m;
    }
};

namespace detail {
inline double pipeline_seconds(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}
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

// ---- stages -------------------------------------------------------------------------------------------------

/// Builds the SurfaceIndex and diagnoses the input; warnings for open / non-manifold / self-intersecting /
/// inconsistently oriented input. Fails when the surface has no usable triangle.
struct IndexStage {
    bool self_intersections = true;  ///< run the (capped) self-intersection search for the report
    static const char* name() { return "index"; }
    static MeshStage completes() { return MeshStage::tree; }  // never the last one: see Pipeline
    static bool is_prefix() { return true; }
    template <class State>
    void run(State& s, StageReport& st) const {
        auto& r = s.report;
        SurfaceDiagnosticsOptions dopt;
        dopt.self_intersections = self_intersections;
        dopt.threads = s.options.threads;
        dopt.max_intersection_work = 20'000'000;
        r.input = diagnose_surface(*s.surface, dopt);
        r.input_topology = surface_topology(*s.surface);
        s.index = std::make_unique<SurfaceIndex>(*s.surface, SurfaceIndexOptions{.threads = s.options.threads});
        r.repairs = s.index->report();
        if (!r.input.closed)
            r.warnings.push_back("input is not closed (" + std::to_string(r.input.num_boundary_edges) + " boundary edges, " +
                                 std::to_string(r.input.num_nonmanifold_edges) +
                                 " non-manifold edges): meshing the region the winding number calls inside");
        if (!r.input.consistently_oriented)
            r.warnings.push_back("input orientation is inconsistent (" + std::to_string(r.input.num_inconsistent_edges) +
                                 " edges); repaired: " + std::to_string(r.repairs.triangles_flipped) + " triangles flipped");
        else if (r.repairs.triangles_flipped > 0)
            r.warnings.push_back("input faced inward: " + std::to_string(r.repairs.triangles_flipped) + " triangles flipped");
        if (r.input.self_intersections_computed && r.input.num_self_intersecting_pairs > 0)
            r.warnings.push_back("input self-intersects (" + std::to_string(r.input.num_self_intersecting_pairs) +
                                 " triangle pairs): meshing the region the winding number calls inside");
        if (r.input.num_degenerate_triangles + r.input.num_duplicate_triangles > 0)
            r.warnings.push_back(std::to_string(r.input.num_degenerate_triangles) + " degenerate and " +
                                 std::to_string(r.input.num_duplicate_triangles) + " duplicate triangles ignored");
        st.cells = static_cast<std::size_t>(s.surface->num_triangles());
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
        const int thin_level = std::min(20, level + std::max(0, s.options.thin_levels));
        TreeOptions to;
        to.max_level = thin_level;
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
        if (thin_level > level)
            tree.refine(any_of(MinLevel{min_level}, band, error_function(idx, eo), thin_feature(idx, thin_level, 4)));
        else if (near_level < level)
            tree.refine(any_of(MinLevel{min_level}, band, error_function(idx, eo)));
        else
            tree.refine(any_of(MinLevel{min_level}, band));
        tree.balance(Connect::Vertex);
        st.cells = tree.num_leaves();
        if (s.options.stop_after == MeshStage::tree) {
            s.mesh = to_hex_mesh(tree);
            compute_boundary(s.mesh);
        }
    }
};

/// Hanging-node removal with a conform policy (TwoRefinement, ThreeRefinement, UniformRefinement).
template <class ConformPolicy>
struct ConformStage {
    static const char* name() { return "conform"; }
    static MeshStage completes() { return MeshStage::conform; }
    static bool is_prefix() { return false; }
    template <class State>
    void run(State& s, StageReport& st) const {
        ConformOptions co;
        co.threads = s.options.threads;
        ConformResult r = conform<ConformPolicy>(*s.tree, co);
        s.mesh = std::move(r.mesh);
        if (s.mesh.boundary.empty()) compute_boundary(s.mesh);
        st.cells = s.tree->num_leaves();
        s.tree.reset();  // the tree is not needed any more: free its memory
    }
};

/// Buffer-zone clearance.
struct CoreStage {
    BufferZoneOptions zone{};  ///< threads and progress are taken from MeshOptions
    static const char* name() { return "core"; }
    static MeshStage completes() { return MeshStage::core; }
    static bool is_prefix() { return false; }
    template <class State>
    void run(State& s, StageReport& st) const {
        BufferZoneOptions zo = zone;
        zo.threads = s.options.threads;
        if (zo.keep_components == 0 && s.report.input.num_components > 0) zo.keep_components = s.report.input.num_components;
        zo.progress = s.options.progress;
        st.cells = s.mesh.hexes.size();
        BufferZoneResult z = clear_buffer_zone(s.mesh, *s.index, zo);
        s.report.buffer_zone = z.report;
        if (z.core.hexes.empty())
            throw Error("no hex lies inside the surface: it encloses nothing, or it is thinner than the cells "
                        "(finest edge " + detail::general_number(s.report.finest_size, 4) + "; try a smaller --size)");
        s.mesh = std::move(z.core);
    }
};

/// Projection onto the surface and buffer layers.
struct BufferStage {
    BufferLayerOptions layer{};  ///< layers, threads and progress are taken from MeshOptions
    /// Blending fallback rounds when the smoothing stage follows (it untangles what is still folded, so the
    /// vertices may stay on the surface; measured: untangling then fails more often). Default 6.
    int blend_rounds_before_smoothing = 6;
    static const char* name() { return "buffer"; }
    static MeshStage completes() { return MeshStage::final; }
    static bool is_prefix() { return false; }
    template <class State>
    void run(State& s, StageReport& st) const {
        BufferLayerOptions lo = layer;
        lo.layers = s.options.buffer_layers;
        if (s.options.smoothing) lo.blend_rounds = blend_rounds_before_smoothing;
        lo.threads = s.options.threads;
        lo.progress = s.options.progress;
        st.cells = s.mesh.hexes.size();
        BufferLayerResult b = add_buffer_layers(s.mesh, *s.index, lo);
        s.report.buffer_layer = b.report;
        if (b.report.folded > 0 && !s.options.smoothing)
            s.report.warnings.push_back(std::to_string(b.report.folded) + " buffer hexes still folded after projection");
        st.message = std::to_string(b.report.folded) + " buffer hexes folded after projection";
        s.mesh = std::move(b.mesh);
    }
};

/// Quality improvement (skipped when MeshOptions::smoothing is off).
struct SmoothStage {
    /// Budgets of the quality stage (threads and progress are taken from MeshOptions). The pipeline's
    /// defaults are lighter than ImproveOptions' own: 4 flow sweeps, optimisation of hexes below 0.3 in
    /// at most 4 passes, 30 s safety net.
    ImproveOptions improve = [] {
        ImproveOptions o;
        o.flow.iterations = 4;
        o.optimize.threshold = 0.3;
        o.optimize.max_passes = 4;
        o.max_seconds = 30;
        return o;
    }();
    static const char* name() { return "smooth"; }
    static MeshStage completes() { return MeshStage::final; }
    static bool is_prefix() { return false; }
    template <class State>
    void run(State& s, StageReport& st) const {
        st.cells = s.mesh.hexes.size();
        if (!s.options.smoothing) {
            st.message = "skipped";
            return;
        }
        ImproveOptions io = improve;
        io.threads = s.options.threads;
        io.progress = s.options.progress;
        const ImproveReport r = improve_quality(s.mesh, *s.index, io);
        s.report.smoothing_ran = true;
        s.report.smoothing_status = to_string(r.status);
        st.message = "pillow " + detail::general_number(r.pillow.seconds, 3) + " s, untangle " +
                     detail::general_number(r.untangle.seconds, 3) + " s, flow " + detail::general_number(r.flow.seconds, 3) +
                     " s, optimize " + detail::general_number(r.optimize.seconds, 3) + " s, repair " +
                     detail::general_number(r.final_repair.seconds, 3) + " s; " + std::to_string(r.hexes_pillowed) +
                     " hexes pillowed, " + std::to_string(r.off_surface_vertices) + " boundary vertices off the surface";
        if (r.status == ImproveStatus::inverted_remaining)
            s.report.warnings.push_back(std::to_string(r.inverted_remaining) + " inverted hexes remain after smoothing");
        if (s.mesh.boundary.empty()) compute_boundary(s.mesh);
    }
};

/// Moves boundary vertices left off the surface (by the folding guard or the smoothing) onto it where the
/// hexes allow (boundary/buffer_layer.hpp, snap_to_surface).
struct SnapStage {
    SnapOptions snap{};
    /// Vertices the guarded snap could not move: move them all onto the surface anyway and untangle the
    /// hexes that fold (interior vertices move; boundary vertices only along the surface); the vertices of
    /// hexes still inverted afterwards go back where they were. Default off (measured on bunny, spot,
    /// fandisk: every vertex ends on the surface, but min SJ drops from 0.05 to 0.002 and the Hausdorff
    /// distance, dominated by unresolved thin parts and sharp edges, barely changes).
    bool force = false;
    /// The forced move and the untangling; returns the boundary vertices still off the surface.
    template <class Surface>
    static Index force_onto_surface(HexMesh& mesh, const Surface& surface, int threads) {
        const double tol = 1e-6 * mesh.bounding_box().diagonal();
        const std::vector<Point> saved = mesh.points;
        std::vector<Index> bv;
        for (const auto& q : mesh.boundary)
            for (Index v : q.nodes) bv.push_back(v);
        std::sort(bv.begin(), bv.end());
        bv.erase(std::unique(bv.begin(), bv.end()), bv.end());
        for (Index v : bv) mesh.points[v] = surface.closest_point(saved[v]).point;
        UntangleOptions uo;
        uo.allow_off_surface = false;
        uo.threads = threads;
        uo.max_seconds = 20;
        UntangleReport ur = untangle(mesh, surface, uo);
        for (int it = 0; it < 4 && ur.inverted_remaining > 0; ++it) {
            // put the vertices of the hexes still inverted back (their old positions were valid)
            for (Index h = 0; h < mesh.num_hexes(); ++h) {
                const HexJacobian J = hex_jacobian(mesh.corners(h));
                if (J.degenerate || !(J.scaled_jacobian > 0))
                    for (Index v : mesh.hexes[h]) mesh.points[v] = saved[v];
            }
            ur.inverted_remaining = 0;
            for (Index h = 0; h < mesh.num_hexes(); ++h) {
                const HexJacobian J = hex_jacobian(mesh.corners(h));
                ur.inverted_remaining += J.degenerate || !(J.scaled_jacobian > 0);
            }
        }
        if (ur.inverted_remaining > 0) mesh.points = saved;
        Index left = 0;
        for (Index v : bv) left += (surface.closest_point(mesh.points[v]).point - mesh.points[v]).norm() > tol;
        return left;
    }
    static const char* name() { return "snap"; }
    static MeshStage completes() { return MeshStage::final; }
    static bool is_prefix() { return false; }
    template <class State>
    void run(State& s, StageReport& st) const {
        st.cells = s.mesh.hexes.size();
        const SnapReport r = snap_to_surface(s.mesh, *s.index, snap);
        st.message = std::to_string(r.off_before) + " boundary vertices off the surface, " + std::to_string(r.snapped) +
                     " snapped, " + std::to_string(r.off_after) + " left";
        if (r.off_after > 0 && force) {
            const Index left = force_onto_surface(s.mesh, *s.index, s.options.threads);
            st.message += "; forced with untangling: " + std::to_string(left) + " left";
        }
    }
};

// ---- the pipeline -------------------------------------------------------------------------------------------

template <class CellPolicyT, class... Stages>
class Pipeline {
public:
    Pipeline() = default;
    explicit Pipeline(Stages... stages) : stages_(std::move(stages)...) {}

    /// Runs the stages on surface; never throws for a failed stage (report.ok = false, report.message).
    MeshResult run(const SurfaceMesh& surface, const MeshOptions& options) const {
        const auto t0 = std::chrono::steady_clock::now();
        PipelineState<CellPolicyT> s;
        s.surface = &surface;
        s.options = options;
        s.report.options = options;
        s.report.ok = true;
        bool stop = false;
        std::apply([&](const auto&... st) { (run_one(st, s, stop), ...); }, stages_);
        finish(s);
        s.report.seconds = detail::pipeline_seconds(t0);
        return {std::move(s.mesh), std::move(s.report)};
    }

private:
    template <class Stage>
    static void run_one(const Stage& stage, PipelineState<CellPolicyT>& s, bool& stop) {
        if (stop) return;
        StageReport st;
        st.name = Stage::name();
        const auto t = std::chrono::steady_clock::now();
        try {
            stage.run(s, st);
        } catch (const Error& e) {
            st.ok = false;
            st.message = e.what();
        } catch (const std::bad_alloc&) {
            st.ok = false;
            st.message = "out of memory";
        } catch (const std::exception& e) {  // an invariant of a stage failed (InvariantError) or a library threw
            st.ok = false;
            st.message = std::string("stage ") + Stage::name() + " failed: " + e.what();
        }
        st.seconds = detail::pipeline_seconds(t);
        st.hexes = s.mesh.hexes.size();
        s.report.stages.push_back(st);
        if (!st.ok) {
            s.report.ok = false;
            s.report.message = st.message;
            s.mesh = HexMesh{};
            stop = true;
            return;
        }
        if (!Stage::is_prefix() && Stage::completes() == s.options.stop_after && s.options.stop_after != MeshStage::final)
            stop = true;
    }

    static void finish(PipelineState<CellPolicyT>& s) {
        auto& r = s.report;
        r.hexes = s.mesh.hexes.size();
        r.points = s.mesh.points.size();
        if (!r.ok || s.mesh.hexes.empty()) return;
        r.quality = summarize_quality(s.mesh, s.options.threads);
        if (s.mesh.boundary.empty()) compute_boundary(s.mesh);
        r.output_topology = boundary_topology(s.mesh);
        r.topology_matches = r.output_topology.components == r.input_topology.components &&
                             r.output_topology.euler == r.input_topology.euler;
        if (s.options.validate) {
            ValidateOptions vo;
            vo.threads = s.options.threads;
            const MeshValidity v = validate_mesh(s.mesh, vo);
            r.validated = true;
            r.valid = v.ok();
            r.conforming = v.conforming();
            const std::pair<const char*, std::size_t> problems[] = {
                {"overshared_faces", v.overshared_faces}, {"misoriented_interior_faces", v.misoriented_interior_faces},
                {"hanging_nodes", v.hanging_nodes}, {"coincident_vertices", v.coincident_vertices},
                {"open_boundary_edges", v.open_boundary_edges}, {"nonmanifold_boundary_edges", v.nonmanifold_boundary_edges},
                {"inconsistent_boundary_edges", v.inconsistent_boundary_edges},
                {"nonmanifold_boundary_vertices", v.nonmanifold_boundary_vertices},
                {"stored_boundary_not_boundary", v.stored_boundary_not_boundary},
                {"stored_boundary_inward", v.stored_boundary_inward}, {"stored_boundary_missing", v.stored_boundary_missing},
                {"inverted_hexes", v.inverted_hexes}, {"degenerate_hexes", v.degenerate_hexes},
                {"duplicate_hexes", v.duplicate_hexes}, {"unused_points", v.unused_points}};
            for (const auto& [name, n] : problems)
                if (n > 0) r.validity_problems += (r.validity_problems.empty() ? "" : ", ") + std::string(name) + " " + std::to_string(n);
            if (!r.valid && r.validity_problems.empty()) r.validity_problems = "volumes do not match";
        }
        if (s.options.fidelity && s.index && s.options.stop_after != MeshStage::tree && s.options.stop_after != MeshStage::conform) {
            const auto t = std::chrono::steady_clock::now();
            r.fidelity = measure_fidelity(s.mesh, *s.index, {.threads = s.options.threads});
            StageReport st;
            st.name = "report";
            st.seconds = detail::pipeline_seconds(t);
            st.hexes = s.mesh.hexes.size();
            r.stages.push_back(st);
        }
        if (r.quality.below_0 > 0) r.warnings.push_back(std::to_string(r.quality.below_0) + " hexes have a negative scaled Jacobian");
        if (s.options.stop_after == MeshStage::final && !r.topology_matches)
            r.warnings.push_back("the mesh boundary's topology differs from the input's (components / Euler characteristics)");
    }

    std::tuple<Stages...> stages_;
};

namespace detail {
template <class Policy, class Conform>
MeshResult run_default_pipeline(const SurfaceMesh& surface, const MeshOptions& options) {
    Pipeline<Policy, IndexStage, TreeStage, ConformStage<Conform>, CoreStage, BufferStage, SmoothStage, SnapStage> p;
    return p.run(surface, options);
}
template <class Policy>
MeshResult run_with_conform(const SurfaceMesh& surface, const MeshOptions& options) {
    if (options.conform == ConformKind::two) {
#ifdef HEXGEN_PIPELINE_HAS_TWO_REFINEMENT
        return run_default_pipeline<Policy, TwoRefinement>(surface, options);
#else
        return run_default_pipeline<Policy, UniformRefinement>(surface, options);
#endif
    }
#ifdef HEXGEN_PIPELINE_HAS_THREE_REFINEMENT
    return run_default_pipeline<Policy, ThreeRefinement>(surface, options);
#else
    MeshResult r;
    r.report.options = options;
    r.report.message = "3-refinement is not available in this build";
    return r;
#endif
}
}  // namespace detail

/// Runs the default pipeline; a meshing failure is reported in result.report (ok = false, message), not thrown.
inline MeshResult try_mesh(const SurfaceMesh& surface, const MeshOptions& options = {}) {
    if (options.buffer_layers != 1 && options.buffer_layers != 2) throw Error("mesh: buffer_layers must be 1 or 2");
    if (options.min_level < 0) throw Error("mesh: min_level must be >= 0");
    if (options.max_level > 20) throw Error("mesh: max_level must be <= 20");
    if (options.tree == TreeKind::octree) return detail::run_with_conform<CubeCell>(surface, options);
    return detail::run_with_conform<RhombicCell>(surface, options);
}

/// Runs the default pipeline; throws hexgen::Error when a stage fails.
inline MeshResult mesh(const SurfaceMesh& surface, const MeshOptions& options = {}) {
    MeshResult r = try_mesh(surface, options);
    if (!r.report.ok) throw Error("meshing failed: " + r.report.message);
    return r;
}

HEXGEN_NAMESPACE_END
