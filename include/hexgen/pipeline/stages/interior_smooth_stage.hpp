// hexgen/pipeline/stages/interior_smooth_stage.hpp
// InteriorSmoothStage: the last stage. Once the boundary is final (after the smoothing, the snap and the feature
// stage), the interior vertices are smoothed again with the boundary fixed: a max-min sweep of the worst hexes
// (quality/optimize.hpp), then the mean ascent of the middling ones (quality/mean_ascent.hpp).
//
// Why a stage of its own: inside the smoothing the mean ascent holds the vertices of the hexes at the boundary
// (MeanAscentOptions::hold_boundary_hexes) and near the worst hexes (keep_clear_below), because the snap stage that
// follows works on those hexes (measured then: armadillo Hausdorff 6.32% -> 6.99% without the hold), and the snap
// may take hexes down to its floor (0.3) after the max-min steps ran. Here nothing follows, so the inner vertices of
// the buffer layer and the core vertices next to it may move: the core hexes there carry most of the mean's gain,
// and the worst hexes the snap left get the max-min sweep again. The boundary is not touched (but by the boundary max-min below, under its guards), so the Hausdorff
// distance and the boundary topology are exactly those of the snap / feature stages; the max-min sweep never
// lowers the minimum of the hexes around a moved vertex, the mean ascent takes no hex below max(floor, the mesh
// minimum) nor one under that below its own value, so the mesh minimum never falls and no hex inverts;
// deterministic on any thread count (colour passes). Skipped when MeshOptions::smoothing is off or the mesh has
// inverted hexes. Measured: see the budgets below and the README sweep.
//
// Boundary max-min (after the interior max-min, before the mean ascent; boundary_max_min): the worst hexes the snap leaves are buffer hexes whose minimum sits
// at a boundary corner (two of its three edges are boundary edges), which the sweep with the boundary fixed
// cannot reach. So the same max-min sweep runs again with the boundary vertices free to slide along the surface
// (tangent step, re-projected onto it; the local surface deviation of a moved vertex may not exceed the mesh's
// largest one), and is kept only when all of these hold: the mesh minimum rose by max_min_gain, the two-sided
// Hausdorff distance (measure_fidelity, as the report measures it) grew by at most hausdorff_slack of itself, and
// no boundary vertex touches another sheet that did not before (boundary_contacts). Otherwise every move of it is
// undone, and the boundary is exactly that of the snap / feature stages. When the Hausdorff guard fails, the sweep
// is tried again with the boundary vertices near the farthest input samples held (hold_fractions). Measured: README
// "Known gaps", session quality6.
//
// Cost (session speed7, 2 threads, CPU-s): bunny.obj default (94 k hexes) 1.6: interior max-min 0.02 (1,020
// visits), boundary max-min 0.88 (its sweeps 0.13, the rest mostly the three measure_fidelity calls of the
// Hausdorff guard), mean ascent 0.68 (101 k visits). --size 0.0065 (2.3 M hexes) 45.6: interior max-min 15.8
// (1.6 M visits: the entry minimum there is 0.395, so the focus band min + 0.1 reaches the 0.5 threshold and takes
// in every hex below 0.495, against those below 0.401 on the default size), boundary 7.3 (sweep 5.1), mean
// ascent 21.3 (2.8 M visits, linear in the hexes). The growth is in what the band holds, not in rescans.
#pragma once
#include <ctime>
#include <optional>
#include <string>
#include <vector>

#include "../../boundary/boundary_contacts.hpp"
#include "../../quality/mean_ascent.hpp"
#include "../../quality/optimize.hpp"
#include "../../quality/shape_smooth.hpp"
#include "../../tree/rhombic_cell.hpp"
#include "../pipeline_state.hpp"
#include "../report.hpp"

HEXGEN_NAMESPACE_BEGIN

struct InteriorSmoothStage {
    /// The settings of both max-min sweeps (interior and boundary): hexes below 0.5, minimum only, the band 0.1
    /// above the current minimum, 2 steps per visit, at most 40 passes, no time budget.
    static OptimizeOptions max_min_sweep(bool move_boundary) {
        OptimizeOptions o;
        o.threshold = 0.5;
        o.mean_weight = 0.0;
        o.focus_band = 0.1;
        o.steps_per_visit = 2;
        o.max_passes = 40;
        o.move_boundary = move_boundary;
        o.max_seconds = 0;
        return o;
    }
    /// Run the stage (default on).
    bool enabled = true;
    /// The max-min sweep: hexes below 0.5 (the smooth models' target), minimum only, the band 0.1 above the
    /// current minimum, at most 40 passes (stops on stall), boundary fixed (the smoothing's max_min settings
    /// otherwise). Measured on the final meshes before this stage: bunny 0.301 -> 0.321 (the snap's 0.3 floor at
    /// the ears), lever 0.354 -> 0.420, cheese 0.256 -> 0.272, decimated-max 0.298 -> 0.299, armadillo 0.321 ->
    /// 0.322 (their worst corners are boundary corners of buffer hexes: two of the three edges there are boundary
    /// edges, which stay). With the smoothing's 0.6 the sweep also worked on models already above 0.5 and cost
    /// mean: sphere 0.862 -> 0.847 for a minimum 0.515 -> 0.530 (0.871 after the mean ascent against 0.875).
    OptimizeOptions max_min = max_min_sweep(false);
    /// The mean ascent: the interior vertices of hexes below 0.9, 2 passes of 2 ascent steps, hexes may fall to 0.5
    /// or the mesh minimum (the larger), no hold near the worst hexes or at the boundary. Measured on the final
    /// bunny mesh (94,051 hexes): mean 0.8695 -> 0.8786 (core hexes 0.952 -> 0.964, buffer 0.796 -> 0.799,
    /// transition 0.695 -> 0.701), minimum unchanged; threshold 0.95: 0.8789 at 10% more time; 10 passes with no
    /// floor: 0.8848 at 3x the time (transition hexes reach only 0.72: see the README on the template's cap);
    /// moving the boundary vertices along the surface as well: +0.002 more.
    MeanAscentOptions mean = [] {
        MeanAscentOptions o;
        o.threshold = 0.9;
        o.floor = 0.5;
        o.keep_clear_below = 0.0;
        o.max_passes = 2;
        o.steps_per_visit = 2;
        o.move_boundary = false;
        o.hold_boundary_hexes = false;
        return o;
    }();
    /// The boundary max-min (see the header comment; off: the boundary is never touched here). Default on.
    bool boundary_max_min = true;
    /// Its sweep: the interior sweep's settings with the boundary vertices sliding on the surface.
    OptimizeOptions boundary = max_min_sweep(true);
    /// After the boundary sweep, the mean ascent (the settings of `mean`) with the boundary vertices sliding too,
    /// under the same guards; the step is then also kept when it raises the mesh mean by boundary_mean_gain
    /// without lowering the minimum. Default off: measured on bunny.obj (boundary step before the interior sweep,
    /// 2 attempts) mean 0.8786 -> 0.8818, minimum and Hausdorff unchanged, but the stage 1.9 -> 4.5 CPU-s.
    bool boundary_mean = false;
    double boundary_mean_gain = 1e-3;  ///< see boundary_mean. Default 1e-3.
    /// The boundary max-min is undone when the Hausdorff distance grows by more than this fraction of itself
    /// (plus 1e-9 of the surface's diagonal, for a mesh already on the surface). Default 0.01.
    double hausdorff_slack = 0.01;
    /// Attempts after the first, while the Hausdorff guard fails: hold the boundary vertices near the input
    /// samples farther than these fractions of the Hausdorff distance (where the distance is made: tips, corners).
    std::vector<double> hold_fractions{0.5, 0.25};
    static const char* name() { return "interior-smooth"; }
    static MeshStage completes() { return MeshStage::final; }
    static bool is_prefix() { return false; }

    /// The max-min sweep is kept only when it raises the mesh minimum by this much; otherwise its moves are
    /// undone (they cost mean for nothing: measured on igea, minimum 0.460 unchanged, mean 0.860 -> 0.858).
    double max_min_gain = 1e-3;
    struct BoundaryResult {
        bool ran = false;
        OptimizeReport sweep;
        bool kept = false;              ///< every guard passed (see the header comment)
        int attempts = 0;               ///< sweeps run (see hold_fractions)
        MeanAscentReport mean;          ///< the boundary mean ascent (boundary_mean), last attempt
        double mean_before = 0, mean_after = 0;
        double min_before = 0, min_after = 0;
        double hausdorff_before = 0, hausdorff_after = 0;  ///< world units
        std::size_t contacts_before = 0, contacts_after = 0;
    };
    /// Boundary vertices held by the boundary max-min where the Hausdorff distance is made: the corners of the
    /// boundary quad nearest to every input sample (the vertices and centroids of the used triangles) farther
    /// than `threshold` from the boundary, and the boundary vertices of the quads around those corners.
    static void hold_near_far_samples(const HexMesh& mesh, const SurfaceIndex& surface, double threshold, int threads,
                                      std::vector<std::uint8_t>& hold) {
        const SurfaceMesh& S = surface.surface();
        std::vector<Point> samples;
        for (Index t = 0; t < S.num_triangles(); ++t) {
            if (!surface.uses_triangle(t)) continue;
            const auto& tri = S.triangles[t];
            samples.push_back((S.points[tri[0]] + S.points[tri[1]] + S.points[tri[2]]) / 3.0);
            for (Index v : tri) samples.push_back(S.points[v]);
        }
        SurfaceMesh bs;
        bs.points = mesh.points;
        for (const auto& q : mesh.boundary) {
            bs.triangles.push_back({q.nodes[0], q.nodes[1], q.nodes[2]});
            bs.triangles.push_back({q.nodes[0], q.nodes[2], q.nodes[3]});
        }
        const SurfaceIndex bidx(bs, {.repair_orientation = false, .threads = threads});
        std::vector<ClosestPoint> cp(samples.size());
        bidx.closest_points(samples, cp, threads);
        std::vector<std::uint8_t> corner(mesh.points.size(), 0);
        for (const auto& c : cp)
            if (c.triangle >= 0 && c.distance > threshold)
                for (Index v : mesh.boundary[static_cast<std::size_t>(c.triangle) / 2].nodes) corner[v] = 1;
        for (const auto& q : mesh.boundary) {
            bool touch = false;
            for (Index v : q.nodes) touch = touch || corner[v];
            if (touch)
                for (Index v : q.nodes) hold[v] = 1;
        }
    }
    /// The boundary max-min on a valid mesh (see the header comment); `locked` vertices held. When an attempt
    /// fails the Hausdorff guard, the next one holds the boundary vertices near the input samples farther than
    /// hold_fractions[k] x the Hausdorff distance before (hold_near_far_samples).
    /// `topology` (built for this mesh) and `entry` (detail::stats_of of the mesh as given) save apply() building
    /// and measuring them again (at 2.3 M hexes about 1 CPU-s); computed here when null.
    BoundaryResult apply_boundary(HexMesh& mesh, const SurfaceIndex& surface, int threads,
                                  const std::vector<std::uint8_t>& locked = {},
                                  const detail::SmoothTopology* topology = nullptr,
                                  const QualityStats* entry_stats = nullptr) const {
        BoundaryResult b;
        detail::ensure_boundary(mesh);
        if (mesh.hexes.empty()) return b;
        b.ran = true;
        std::optional<detail::SmoothTopology> own_topology;
        const detail::SmoothTopology& topo = detail::use_topology(mesh, topology, own_topology);
        const std::vector<Point> saved = mesh.points;
        const QualityStats entry = entry_stats ? *entry_stats : detail::stats_of(mesh, threads);
        b.min_before = entry.min;
        const double mean_before = entry.mean;
        OptimizeOptions bo = boundary;
        bo.move_boundary = true;
        bo.threads = threads;
        bo.locked = locked;
        bo.locked.resize(mesh.points.size(), 0);
        bo.slide = nullptr;
        {
            const detail::LocalContext ctx{mesh, topo};
            bo.max_deviation = detail::max_surface_deviation(ctx, surface, threads);
        }
        const FidelityOptions fo{.threads = threads};
        double allowed = -1;  // the Hausdorff bound, measured on the entry mesh when first needed
        for (int attempt = 0; attempt <= static_cast<int>(hold_fractions.size()); ++attempt) {
            if (attempt > 0) {
                mesh.points = saved;
                hold_near_far_samples(mesh, surface, hold_fractions[attempt - 1] * b.hausdorff_before, threads, bo.locked);
            }
            ++b.attempts;
            b.sweep = optimize_worst(mesh, surface, bo, &topo);
            const QualityStats after_sweep = detail::stats_of(mesh, threads);
            b.min_after = after_sweep.min;
            const bool min_gain = b.sweep.vertices_moved > 0 && b.min_after >= b.min_before + max_min_gain;
            if (boundary_mean) {
                MeanAscentOptions ao = mean;
                ao.move_boundary = true;
                ao.threads = threads;
                ao.locked = bo.locked;
                ao.max_deviation = bo.max_deviation;
                b.mean = raise_mean(mesh, surface, ao, &topo);
                const QualityStats st = detail::stats_of(mesh, threads);
                b.min_after = st.min;
                b.mean_before = mean_before;
                b.mean_after = st.mean;
            }
            const bool mean_gain = boundary_mean && b.min_after >= b.min_before && b.mean_after >= mean_before + boundary_mean_gain;
            if (!min_gain && !mean_gain) break;  // holding more cannot help
            if (allowed < 0) {
                std::vector<Point> swept = saved;
                mesh.points.swap(swept);
                b.hausdorff_before = measure_fidelity(mesh, surface, fo).hausdorff;
                mesh.points.swap(swept);
                allowed = (1 + hausdorff_slack) * b.hausdorff_before + 1e-9 * surface.diagonal();
            }
            b.hausdorff_after = measure_fidelity(mesh, surface, fo).hausdorff;
            if (b.hausdorff_after > allowed) continue;
            b.contacts_after = boundary_contacts(mesh, 1e-4, threads).size();
            if (b.contacts_after > 0) {
                HexMesh prev;
                prev.points = saved;
                prev.hexes = mesh.hexes;
                prev.boundary = mesh.boundary;
                b.contacts_before = boundary_contacts(prev, 1e-4, threads).size();
            }
            b.kept = b.contacts_after <= b.contacts_before;
            break;
        }
        if (!b.kept) mesh.points = saved;
        return b;
    }
    /// RD tree only: before the two steps, the global shape smoothing of the interior vertices
    /// (quality/shape_smooth.hpp: conjugate gradients on the inverse mean ratio of every corner, `shape`). The RD
    /// core is made of affine copies of the rhombohedron (0.7698 at every corner), where the local smoothers stall;
    /// the descent may lower the minimum, so the result (shape smoothing, max-min sweep, mean ascent) is kept only
    /// when the mesh minimum did not fall and the mean rose; otherwise the points are put back and the two steps run
    /// alone. Measured (`--tree rd`, final meshes, min / mean SJ): sphere 0.359 / 0.734 -> 0.439 / 0.817, bunny
    /// 0.216 / 0.696 -> 0.216 / 0.759 (300 iterations; README "RD tree" for the sweep). The octree path never runs it.
    bool shape_rd = true;
    ShapeSmoothOptions shape{};  ///< threads are taken from MeshOptions
    struct Result {
        OptimizeReport max_min;
        bool max_min_kept = false;  ///< the sweep raised the minimum by max_min_gain and was kept
        MeanAscentReport mean;
        BoundaryResult boundary;    ///< the boundary max-min (when apply was given the surface)
        ShapeSmoothReport shape;    ///< the shape smoothing, when it ran (apply_shaped)
        bool shape_kept = false;    ///< ... and its result was kept
    };
    /// Both steps on a mesh (its boundary quads computed when empty): interior vertices only, `locked` ones held.
    /// With `surface` (and boundary_max_min), the boundary max-min runs between the two, from the interior
    /// sweep's result, so the minimum is never below that of the interior sweep alone.
    /// `entry_stats`: detail::stats_of of the mesh as given, when the caller has it (run() does).
    Result apply(HexMesh& mesh, int threads, const std::vector<std::uint8_t>& locked = {}, const SurfaceIndex* surface = nullptr,
                 const QualityStats* entry_stats = nullptr) const {
        detail::ensure_boundary(mesh);
        const detail::SmoothTopology topo = detail::build_topology(mesh);
        const detail::NoSurface fixed;  // no projector: boundary vertices stay (and move_boundary is forced off)
        Result r;
        OptimizeOptions mo = max_min;
        mo.move_boundary = false;
        mo.threads = threads;
        mo.locked = locked;
        QualityStats current;  // the stats of the mesh after the interior sweep (kept or undone)
        {
            const std::vector<Point> saved = mesh.points;
            const QualityStats before = entry_stats ? *entry_stats : detail::stats_of(mesh, threads);
            r.max_min = optimize_worst(mesh, fixed, mo, &topo);
            current = detail::stats_of(mesh, threads);
            r.max_min_kept = current.min >= before.min + max_min_gain;
            if (!r.max_min_kept) {
                mesh.points = saved;
                current = before;
            }
        }
        if (surface && boundary_max_min) r.boundary = apply_boundary(mesh, *surface, threads, locked, &topo, &current);
        MeanAscentOptions ao = mean;
        ao.move_boundary = false;
        ao.threads = threads;
        ao.locked = locked;
        r.mean = raise_mean(mesh, fixed, ao, &topo);
        return r;
    }

    /// The shape smoothing, then apply(); kept when the minimum did not fall and the mean rose, else apply() alone.
    /// All or nothing: putting back only the vertices of the hexes that fell below the entry minimum made the mixed
    /// hexes between old and new positions invert (measured on cube.off `--tree rd`: 1 hex at 0.3161 against the
    /// entry's 0.3169, then -0.94 after one round of putting back), so that case keeps the plain steps.
    Result apply_shaped(HexMesh& mesh, int threads, const std::vector<std::uint8_t>& locked = {},
                        const SurfaceIndex* surface = nullptr) const {
        detail::ensure_boundary(mesh);
        const std::vector<Point> saved = mesh.points;
        const QualityStats before = detail::stats_of(mesh, threads);
        ShapeSmoothOptions so = shape;
        so.threads = threads;
        const ShapeSmoothReport sr = shape_smooth(mesh, so, locked);
        if (sr.moved) {
            Result r = apply(mesh, threads, locked, surface);
            r.shape = sr;
            const QualityStats after = detail::stats_of(mesh, threads);
            if (after.inverted == 0 && after.min >= before.min && after.mean > before.mean) {
                r.shape_kept = true;
                return r;
            }
            mesh.points = saved;
        }
        Result r = apply(mesh, threads, locked, surface);
        r.shape = sr;
        return r;
    }

    template <class State>
    void run(State& s, StageReport& st) const {
        st.cells = s.mesh.hexes.size();
        if (!enabled || !s.options.smoothing || s.mesh.hexes.empty()) {
            st.message = "skipped";
            return;
        }
        detail::ensure_boundary(s.mesh);
        const QualityStats before = detail::stats_of(s.mesh, s.options.threads);
        if (before.inverted > 0) {  // both steps need a valid start; the report says so elsewhere
            st.message = "skipped: inverted hexes";
            return;
        }
        const double c0 = static_cast<double>(std::clock()) / CLOCKS_PER_SEC;
        const bool rd = std::is_same_v<typename State::policy_type, RhombicCell>;
        const Result r = rd && shape_rd ? apply_shaped(s.mesh, s.options.threads, s.locked, s.index.get())
                                        : apply(s.mesh, s.options.threads, s.locked, s.index.get(), &before);
        const BoundaryResult& br = r.boundary;
        const QualityStats after = detail::stats_of(s.mesh, s.options.threads);
        if (s.report.smoothing_ran) {
            s.report.smoothing.steps.push_back(MeshReport::SmoothingStep::of(
                "interior", true, after, 0.0, static_cast<double>(std::clock()) / CLOCKS_PER_SEC - c0));
        }
        if (rd && shape_rd)
            st.message += "shape " + std::to_string(r.shape.iterations) + " iterations, corner energy " +
                          detail::general_number(r.shape.energy_before, 4) + " -> " + detail::general_number(r.shape.energy_after, 4) +
                          (r.shape_kept ? " (kept); " : " (undone: minimum fell or no gain); ");
        if (br.ran)
            st.message += "boundary max-min " + std::to_string(br.sweep.vertices_moved) + " vertices, min " +
                         detail::general_number(br.min_before, 4) + " -> " + detail::general_number(br.min_after, 4) +
                         ", Hausdorff " + detail::general_number(br.hausdorff_before, 4) + " -> " + detail::general_number(br.hausdorff_after, 4) +
                         ", " + std::to_string(br.attempts) + " attempts, contacts " + std::to_string(br.contacts_before) + " -> " + std::to_string(br.contacts_after) +
                         (br.kept ? " (kept); " : " (undone); ");
        st.message += "max-min " + std::to_string(r.max_min.vertices_moved) + (r.max_min_kept ? "" : " (undone: no gain)") +
                     " and mean " + std::to_string(r.mean.vertices_moved) + " interior vertices moved; min SJ " + detail::general_number(before.min, 4) + " -> " +
                     detail::general_number(after.min, 4) + ", mean " + detail::general_number(before.mean, 4) + " -> " +
                     detail::general_number(after.mean, 4);
    }
};

HEXGEN_NAMESPACE_END
