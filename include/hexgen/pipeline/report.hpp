// hexgen/pipeline/report.hpp
// MeshReport: what the pipeline did and how good the result is, and the fidelity measurement.
//
//   FidelityReport measure_fidelity(mesh, input_index, options)
//       two-sided Hausdorff distance between the mesh boundary quads and the input surface: the boundary
//       quads are sampled on a bilinear grid and measured against the input's SurfaceIndex; the input
//       triangles are sampled on a barycentric grid and measured against a SurfaceIndex built on the
//       triangulated boundary. Also the mean distance (over both sample sets) and the relative volume
//       difference |V_mesh - V_surface| / V_surface (V_surface from the repaired, outward input).
//       Distances are reported absolute and relative to the input's bounding-box diagonal.
//   std::string to_json(const MeshReport&)       the whole report as one JSON object
//   std::string summary_text(const MeshReport&)  a few lines for a terminal
#pragma once
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "../boundary/buffer_layer.hpp"
#include "../boundary/buffer_zone.hpp"
#include "../boundary/surface_topology.hpp"
#include "../conform/validate.hpp"
#include "../core/hex_mesh.hpp"
#include "../geometry/surface_diagnostics.hpp"
#include "../geometry/surface_index.hpp"
#include "../quality/quality_summary.hpp"
#include "options.hpp"

HEXGEN_NAMESPACE_BEGIN

struct StageReport {
    std::string name;         ///< "index", "tree", "conform", "core", "buffer", "smooth"
    double seconds = 0.0;     ///< wall time
    double cpu_seconds = 0.0; ///< CPU time of the process (all threads) during the stage (std::clock)
    std::size_t cells = 0;    ///< tree leaves (tree stage) or hexes in, where meaningful
    std::size_t hexes = 0;    ///< hexes of the mesh after the stage
    bool ok = true;
    std::string message;      ///< why it failed, or a note
};

/// One attempt of the topology retry (try_mesh): the first run, a local refinement around the input samples
/// the core missed, or the whole surface band finer.
struct TopologyAttempt {
    std::string kind;              ///< "first", "clearance" (the paper's), "local" (refine_points), "band" (thin_min_levels) or "restore" (topology_restore)
    int levels = 0;                ///< levels added (locally or to the whole band)
    std::size_t refine_points = 0; ///< local: input-surface samples refined around (before thinning)
    double miss_distance = 0.0;    ///< local: farthest sample from the core boundary it was built from (world)
    std::size_t cells = 0;         ///< tree leaves
    std::size_t core_hexes = 0;    ///< hexes of the core (0: the run failed before it)
    Index core_components = 0;     ///< of the core boundary
    std::int64_t core_euler = 0;   ///< total Euler characteristic of the core boundary
    bool core_matches = false;     ///< the core's boundary topology equals the input's
    bool restore = false;          ///< the clearance's topology restoration was allowed (MeshOptions::topology_restore)
    bool restored = false;         ///< ... and its core was kept (report.core_restored)
    bool meshed = false;           ///< meshed to the end (final_euler is meaningful)
    std::int64_t final_euler = 0;  ///< of the final mesh boundary (when meshed)
    double seconds = 0.0;          ///< wall time of the attempt (to the core, plus the rest when meshed on)
    std::string outcome;           ///< "kept", "core mismatch", "over budget", "failed: ...", "final invalid", ...
};

struct FidelityReport {
    bool computed = false;
    double hausdorff = 0.0;                 ///< max of the two one-sided distances (world units)
    double mesh_to_surface = 0.0;           ///< max over boundary-quad samples of the distance to the input
    double surface_to_mesh = 0.0;           ///< max over input samples of the distance to the boundary
    double mean_distance = 0.0;             ///< mean over all samples of both directions
    double hausdorff_relative = 0.0;        ///< hausdorff / diagonal
    double mean_distance_relative = 0.0;    ///< mean_distance / diagonal
    double mesh_volume = 0.0;               ///< sum of hex volumes
    double surface_volume = 0.0;            ///< volume enclosed by the repaired input
    double relative_volume_difference = 0.0;///< |mesh - surface| / |surface|
    std::size_t samples = 0;
};

struct FidelityOptions {
    double spacing = 0.0;  ///< sample spacing (world); 0: diagonal / 300. Default 0.
    int max_per_edge = 6;  ///< at most this many samples along a face edge. Default 6.
    int threads = 0;       ///< worker threads (<= 0: all). Default 0.
};

struct MeshReport {
    bool ok = false;                    ///< the requested stages all succeeded
    std::string message;                ///< failure reason (empty when ok)
    std::vector<std::string> warnings;  ///< input defects, repairs, quality notes
    std::string input_name;             ///< file name or "builtin"
    MeshOptions options;
    int finest_level = 0;               ///< finest tree level used
    double finest_size = 0.0;           ///< world edge of a finest cell
    Index thin_triangles = 0;           ///< surface triangles on a thin part (local_thickness), when thin_parts
    double min_thickness = 0.0;         ///< thinnest part found (2 x medial radius, world), 0 when none
    int thin_extra_levels = 0;          ///< extra band levels the thin parts asked for (uniform mode)
    std::size_t sharp_points = 0;       ///< sample points at sharp convex corners / creases (MeshOptions::sharp_levels)
    SurfaceDiagnostics input;           ///< diagnostics of the input surface
    SurfaceReport repairs;              ///< what SurfaceIndex repaired
    SurfaceTopology input_topology;     ///< components / Euler characteristics of the input
    SurfaceTopology core_topology;      ///< of the core boundary after buffer-zone clearance (core stage)
    /// MeshOptions::topology_restore: the plain clearance's core differed from the input and the clearance with
    /// the topology restoration (BufferZoneOptions::restore_topology) was kept (closer to the input or equal)
    bool core_restored = false;
    std::int64_t core_euler_plain = 0;  ///< total Euler characteristic of the plain clearance's core (when restoration ran)
    int topology_extra_levels = 0;      ///< band levels added by the topology retry (MeshOptions::topology_levels)
    int topology_local_levels = 0;      ///< levels the kept topology retry added locally (around refine points)
    std::vector<TopologyAttempt> topology_attempts;  ///< every attempt of the topology retry (empty: no retry)
    std::vector<StageReport> stages;
    BufferZoneReport buffer_zone;
    BufferLayerReport buffer_layer;
    bool smoothing_ran = false;
    std::string smoothing_status;       ///< ImproveStatus as text
    QualitySummary quality;
    FidelityReport fidelity;
    SurfaceTopology output_topology;    ///< of the mesh boundary
    bool topology_matches = false;      ///< same number of components and the same Euler characteristics
    bool validated = false;
    bool valid = false;                 ///< validate_mesh(...).ok()
    bool conforming = false;            ///< validate_mesh(...).conforming()
    std::string validity_problems;      ///< the nonzero problem counts of validate_mesh, e.g. "inverted_hexes 4"
    /// The mesh has inverted hexes or failed validation (meaningful for the final stage).
    bool mesh_invalid() const { return quality.below_0 > 0 || (validated && !valid); }
    std::size_t hexes = 0, points = 0;
    double seconds = 0.0;               ///< total wall time
    double cpu_seconds = 0.0;           ///< total CPU time of the process (all threads) during the pipeline
    // --- sharp features (pipeline/stages/feature_stage.hpp) ---------------------------------------------
    /// What the feature stage did (MeshOptions::features); distances are relative to the input's diagonal.
    struct Features {
        bool ran = false;                     ///< the feature stage ran (mode != none)
        std::string source;                   ///< "detect" or the feature file's path
        std::size_t curves_found = 0;         ///< feature curves of the input
        std::size_t curves_preserved = 0;     ///< curves represented by a chain of mesh edges
        std::size_t corners_found = 0;        ///< feature corners of the input
        std::size_t corners_matched = 0;      ///< corners that are mesh vertices at the corner's position
        std::vector<double> curve_distance;   ///< per curve, two-sided Hausdorff curve <-> chain / diagonal (-1: no chain)
        std::vector<double> curve_target_distance;  ///< per curve, the same with every chain node at its target
                                              ///< (the path's own distance; -1: no chain)
        std::vector<std::size_t> curve_nodes_short;  ///< per curve, chain nodes the quality guard left short
        double max_distance = 0.0;            ///< max of curve_distance over preserved curves
        std::size_t curves_within_tolerance = 0;  ///< preserved curves with distance <= tolerance
        double tolerance = 0.0;               ///< the stage's distance target (relative)
        std::size_t nodes_backed_off = 0;     ///< feature nodes left short of their curve to keep hexes valid
        std::size_t hexes_over_curve = 0;     ///< hexes with more than two edges on one curve
        std::size_t hexes_over_patch = 0;     ///< hexes with more than one boundary face on one surface patch
        std::size_t hexes_curve_turn = 0;     ///< hexes in which a chain turns: two or more edges of one curve at a
                                              ///< chain node (features/feature_pillow.hpp; includes hexes_over_curve)
        bool reverted = false;                ///< preservation left inverted hexes: the mesh before it was kept
        double seconds = 0.0;                 ///< wall time of the stage
    };
    Features features{};
    // ---------------------------------------------------------------------------------------------------
    // --- quality stage (pipeline/stages/smooth_stage.hpp, quality/improve.hpp) --------------------------
    /// Scaled-Jacobian quality after each step of the smoothing stage (issue 7 item 6).
    struct SmoothingStep {
        std::string name;          ///< "before", "pillow", "untangle", "fit", "flow", "optimize", "max_min", "patch", "polish", "mean", "repair",
                                   ///< then "interior" (InteriorSmoothStage, after the snap and feature stages)
        bool ran = false;          ///< false: skipped (quality as after the previous step)
        double min = 0.0;          ///< minimum scaled Jacobian after the step
        double mean = 0.0;         ///< mean scaled Jacobian after the step
        std::size_t inverted = 0;  ///< inverted or degenerate hexes after the step
        std::size_t below_0_2 = 0; ///< hexes below 0.2
        std::size_t below_0_5 = 0; ///< hexes below 0.5
        double seconds = 0.0;      ///< wall time of the step
        double cpu_seconds = 0.0;  ///< CPU time of the step, all threads of the process (std::clock)
        /// A step from the quality after it (a QualityStats: min, mean, inverted, below_0_2, below_0_5).
        template <class Stats>
        static SmoothingStep of(std::string step_name, bool step_ran, const Stats& q, double wall, double cpu) {
            SmoothingStep st;
            st.name = std::move(step_name);
            st.ran = step_ran;
            st.min = q.min;
            st.mean = q.mean;
            st.inverted = static_cast<std::size_t>(q.inverted);
            st.below_0_2 = static_cast<std::size_t>(q.below_0_2);
            st.below_0_5 = static_cast<std::size_t>(q.below_0_5);
            st.seconds = wall;
            st.cpu_seconds = cpu;
            return st;
        }
    };
    struct Smoothing {
        std::vector<SmoothingStep> steps;     ///< in order, "before" first
        std::size_t vertices_fitted = 0;      ///< boundary vertices put onto the surface by the fit step
        bool fit_reverted = false;            ///< the fit made hexes it could not untangle and was undone
        std::size_t hexes_pillowed = 0;       ///< hexes added by boundary pillowing
        std::size_t hexes_untangled = 0;      ///< inverted hexes repaired
        std::size_t vertices_moved = 0;       ///< vertices whose position changed
        std::size_t locked_vertices = 0;      ///< vertices held fixed (sharp boundary turns, caller's locks)
        std::size_t off_surface_vertices = 0; ///< boundary vertices left off the surface
        double deviation_before = 0.0;        ///< max distance of boundary samples to the surface on entry (world)
        double deviation_after = 0.0;         ///< ... on exit
        bool time_budget_hit = false;         ///< a step stopped on the time safety net
    };
    Smoothing smoothing{};
    // ---------------------------------------------------------------------------------------------------
};

namespace detail {
inline double tet_split_volume(const std::array<Point, 8>& P) {
    static constexpr int t[6][4] = {{0, 1, 2, 6}, {0, 2, 3, 6}, {0, 3, 7, 6}, {0, 7, 4, 6}, {0, 4, 5, 6}, {0, 5, 1, 6}};
    double v = 0;
    for (const auto& q : t) v += (P[q[1]] - P[q[0]]).dot((P[q[2]] - P[q[0]]).cross(P[q[3]] - P[q[0]])) / 6.0;
    return v;
}
}  // namespace detail

/// Two-sided Hausdorff distance, mean distance and volume difference (see the header comment).
inline FidelityReport measure_fidelity(const HexMesh& mesh, const SurfaceIndex& input, const FidelityOptions& opt = {}) {
    FidelityReport r;
    if (mesh.hexes.empty()) return r;
    HexMesh tmp;
    const HexMesh* mp = &mesh;
    if (mesh.boundary.empty()) {
        tmp = mesh;
        compute_boundary(tmp);
        mp = &tmp;
    }
    const HexMesh& M = *mp;
    const double diag = std::max(input.diagonal(), 1e-300);
    const double spacing = opt.spacing > 0 ? opt.spacing : diag / 300.0;
    const int maxk = std::max(1, opt.max_per_edge);

    // mesh -> surface
    std::vector<Point> samples;
    for (const auto& q : M.boundary) {
        const Point& a = M.points[q.nodes[0]];
        const Point& b = M.points[q.nodes[1]];
        const Point& c = M.points[q.nodes[2]];
        const Point& d = M.points[q.nodes[3]];
        const double e = std::max({(b - a).norm(), (c - b).norm(), (d - c).norm(), (a - d).norm()});
        const int k = std::clamp(static_cast<int>(std::ceil(e / spacing)), 1, maxk);
        for (int i = 0; i <= k; ++i)
            for (int j = 0; j <= k; ++j) {
                const double s = double(i) / k, t = double(j) / k;
                samples.push_back((1 - s) * (1 - t) * a + s * (1 - t) * b + s * t * c + (1 - s) * t * d);
            }
    }
    std::vector<ClosestPoint> cp(samples.size());
    input.closest_points(samples, cp, opt.threads);
    double sum = 0;
    for (const auto& c : cp) {
        r.mesh_to_surface = std::max(r.mesh_to_surface, c.distance);
        sum += c.distance;
    }
    std::size_t n = samples.size();

    // surface -> mesh
    SurfaceMesh bs;
    bs.points = M.points;
    for (const auto& q : M.boundary) {
        bs.triangles.push_back({q.nodes[0], q.nodes[1], q.nodes[2]});
        bs.triangles.push_back({q.nodes[0], q.nodes[2], q.nodes[3]});
    }
    const SurfaceIndex bidx(bs, {.repair_orientation = false, .threads = opt.threads});
    const SurfaceMesh& S = input.surface();
    samples.clear();
    double vol = 0;
    for (Index t = 0; t < S.num_triangles(); ++t) {
        if (!input.uses_triangle(t)) continue;
        const Point& a = S.points[S.triangles[t][0]];
        const Point& b = S.points[S.triangles[t][1]];
        const Point& c = S.points[S.triangles[t][2]];
        vol += a.dot(b.cross(c)) / 6.0;
        const double e = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
        const int k = std::clamp(static_cast<int>(std::ceil(e / spacing)), 1, maxk);
        for (int i = 0; i <= k; ++i)
            for (int j = 0; i + j <= k; ++j) {
                const double s = double(i) / k, u = double(j) / k;
                samples.push_back(a + s * (b - a) + u * (c - a));
            }
    }
    cp.assign(samples.size(), ClosestPoint{});
    bidx.closest_points(samples, cp, opt.threads);
    for (const auto& c : cp) {
        r.surface_to_mesh = std::max(r.surface_to_mesh, c.distance);
        sum += c.distance;
    }
    n += samples.size();
    r.samples = n;
    r.hausdorff = std::max(r.mesh_to_surface, r.surface_to_mesh);
    r.mean_distance = n ? sum / n : 0.0;
    r.hausdorff_relative = r.hausdorff / diag;
    r.mean_distance_relative = r.mean_distance / diag;
    double mv = 0;
    for (Index h = 0; h < M.num_hexes(); ++h) mv += detail::tet_split_volume(M.corners(h));
    r.mesh_volume = mv;
    r.surface_volume = vol;
    r.relative_volume_difference = std::abs(vol) > 0 ? std::abs(mv - vol) / std::abs(vol) : 0.0;
    r.computed = true;
    return r;
}

namespace detail {
struct JsonOut {
    std::string s;
    bool first = true;
    void key(const char* k) {
        if (!first) s += ",";
        first = false;
        s += "\"";
        s += k;
        s += "\":";
    }
    void num(const char* k, double v) {
        key(k);
        s += json_number(v);
    }
    void integer(const char* k, long long v) {
        key(k);
        s += std::to_string(v);
    }
    void boolean(const char* k, bool v) {
        key(k);
        s += v ? "true" : "false";
    }
    void str(const char* k, const std::string& v) {
        key(k);
        s += json_string(v);
    }
    void raw(const char* k, const std::string& v) {
        key(k);
        s += v;
    }
};

inline std::string topology_json(const SurfaceTopology& t) {
    JsonOut o;
    o.s = "{";
    o.integer("components", t.components);
    std::string e = "[";
    for (std::size_t i = 0; i < t.euler.size(); ++i) e += (i ? "," : "") + std::to_string(t.euler[i]);
    o.raw("euler_characteristics", e + "]");
    o.boolean("closed", t.closed);
    o.boolean("manifold", t.manifold);
    o.integer("boundary_edges", t.boundary_edges);
    o.integer("non_manifold_edges", t.non_manifold_edges);
    o.integer("non_manifold_vertices", t.non_manifold_vertices);
    return o.s + "}";
}
}  // namespace detail

inline std::string to_json(const MeshReport& r) {
    using detail::JsonOut;
    JsonOut o;
    o.s = "{";
    o.str("hexgen_version", HEXGEN_VERSION_STRING);
    o.str("input", r.input_name);
    o.boolean("ok", r.ok);
    o.str("message", r.message);
    {
        std::string w = "[";
        for (std::size_t i = 0; i < r.warnings.size(); ++i) w += (i ? "," : "") + detail::json_string(r.warnings[i]);
        o.raw("warnings", w + "]");
    }
    {
        JsonOut p;
        p.s = "{";
        const MeshOptions& m = r.options;
        p.str("tree", to_string(m.tree));
        p.str("conform", to_string(m.conform));
        p.integer("min_level", m.min_level);
        p.integer("max_level", m.max_level);
        p.num("error_tol", m.error_tol);
        p.num("size", m.size);
        p.num("size_abs", m.size_abs);
        p.integer("buffer_layers", m.buffer_layers);
        p.integer("core_smooth_rounds", m.core_smooth_rounds);
        p.boolean("thin_parts", m.thin_parts);
        p.integer("thin_max_levels", m.thin_max_levels);
        p.num("thin_cells_across", m.thin_cells_across);
        p.num("thin_halo", m.thin_halo);
        p.num("thin_inner_margin", m.thin_inner_margin);
        p.boolean("thin_local", m.thin_local);
        p.boolean("smoothing", m.smoothing);
        p.integer("threads", m.threads);
        p.integer("max_cells", static_cast<long long>(m.max_cells));
        p.str("stop_after", to_string(m.stop_after));
        p.integer("finest_level", r.finest_level);
        p.num("finest_size", r.finest_size);
        p.integer("thin_triangles", r.thin_triangles);
        p.num("min_thickness", r.min_thickness);
        p.integer("thin_extra_levels", r.thin_extra_levels);
        p.integer("sharp_levels", m.sharp_levels);
        p.num("clearance", m.clearance);
        p.integer("sharp_points", static_cast<long long>(r.sharp_points));
        p.integer("thin_min_levels", m.thin_min_levels);
        p.integer("topology_levels", m.topology_levels);
        p.integer("topology_max_cells", static_cast<long long>(m.topology_max_cells));
        p.integer("topology_extra_levels", r.topology_extra_levels);
        o.raw("options", p.s + "}");
    }
    o.raw("input_diagnostics", to_json(r.input));
    {
        JsonOut p;
        p.s = "{";
        const SurfaceReport& s = r.repairs;
        p.integer("triangles", s.triangles);
        p.integer("used_triangles", s.used_triangles);
        p.integer("degenerate_triangles", s.degenerate_triangles);
        p.integer("duplicate_triangles", s.duplicate_triangles);
        p.boolean("orientation_repaired", s.orientation_repaired);
        p.integer("components_flipped", s.components_flipped);
        p.integer("triangles_flipped", s.triangles_flipped);
        p.integer("boundary_edges", s.boundary_edges);
        p.integer("non_manifold_edges", s.non_manifold_edges);
        p.integer("orientation_conflicts", s.orientation_conflicts);
        o.raw("repairs", p.s + "}");
    }
    o.raw("input_topology", detail::topology_json(r.input_topology));
    o.raw("core_topology", detail::topology_json(r.core_topology));
    o.boolean("core_restored", r.core_restored);
    o.integer("core_euler_plain", r.core_euler_plain);
    o.integer("topology_local_levels", r.topology_local_levels);
    {
        std::string a = "[";
        for (std::size_t i = 0; i < r.topology_attempts.size(); ++i) {
            const TopologyAttempt& t = r.topology_attempts[i];
            JsonOut p;
            p.s = "{";
            p.str("kind", t.kind);
            p.integer("levels", t.levels);
            p.integer("refine_points", static_cast<long long>(t.refine_points));
            p.num("miss_distance", t.miss_distance);
            p.integer("cells", static_cast<long long>(t.cells));
            p.integer("core_hexes", static_cast<long long>(t.core_hexes));
            p.integer("core_components", t.core_components);
            p.integer("core_euler", t.core_euler);
            p.boolean("core_matches", t.core_matches);
            p.boolean("restore", t.restore);
            p.boolean("restored", t.restored);
            p.boolean("meshed", t.meshed);
            p.integer("final_euler", t.final_euler);
            p.num("seconds", t.seconds);
            p.str("outcome", t.outcome);
            a += (i ? "," : "") + p.s + "}";
        }
        o.raw("topology_attempts", a + "]");
    }
    {
        std::string st = "[";
        for (std::size_t i = 0; i < r.stages.size(); ++i) {
            const StageReport& s = r.stages[i];
            JsonOut p;
            p.s = "{";
            p.str("name", s.name);
            p.num("seconds", s.seconds);
            p.num("cpu_seconds", s.cpu_seconds);
            p.integer("cells", static_cast<long long>(s.cells));
            p.integer("hexes", static_cast<long long>(s.hexes));
            p.boolean("ok", s.ok);
            p.str("message", s.message);
            st += (i ? "," : "") + p.s + "}";
        }
        o.raw("stages", st + "]");
    }
    {
        JsonOut p;
        p.s = "{";
        const BufferZoneReport& z = r.buffer_zone;
        p.integer("input_hexes", z.input_hexes);
        p.integer("removed_near", z.removed_near);
        p.integer("removed_transition", z.removed_transition);
        p.integer("removed_weak", z.removed_weak);
        p.integer("removed_non_manifold", z.removed_non_manifold);
        p.integer("removed_small", z.removed_small);
        p.integer("filled_pinches", z.filled_pinches);
        p.integer("filled_tunnels", z.filled_tunnels);
        p.integer("restore_candidates", z.restore_candidates);
        p.integer("restored", z.restored);
        p.integer("restored_kept", z.restored_kept);
        p.integer("rounds", z.rounds);
        p.integer("components", z.components);
        p.integer("core_hexes", z.core_hexes);
        p.integer("boundary_quads", z.boundary_quads);
        o.raw("buffer_zone", p.s + "}");
    }
    {
        JsonOut p;
        p.s = "{";
        const BufferLayerReport& b = r.buffer_layer;
        p.integer("boundary_vertices", b.boundary_vertices);
        p.integer("normal_guided", b.normal_guided);
        p.integer("wrong_sheet", b.wrong_sheet);
        p.integer("surface_smoothed", b.surface_smoothed);
        p.integer("blended", b.blended);
        p.integer("reached", b.reached);
        p.integer("folded", b.folded);
        p.integer("buffer_hexes", b.buffer_hexes);
        p.num("min_buffer_scaled_jacobian", b.min_buffer_scaled_jacobian);
        p.num("max_projection_distance", b.max_projection_distance);
        o.raw("buffer_layer", p.s + "}");
    }
    o.boolean("smoothing_ran", r.smoothing_ran);
    o.str("smoothing_status", r.smoothing_status);
    o.raw("quality", to_json(r.quality));
    {
        JsonOut p;
        p.s = "{";
        const FidelityReport& f = r.fidelity;
        p.boolean("computed", f.computed);
        p.num("hausdorff", f.hausdorff);
        p.num("hausdorff_relative", f.hausdorff_relative);
        p.num("mesh_to_surface", f.mesh_to_surface);
        p.num("surface_to_mesh", f.surface_to_mesh);
        p.num("mean_distance", f.mean_distance);
        p.num("mean_distance_relative", f.mean_distance_relative);
        p.num("mesh_volume", f.mesh_volume);
        p.num("surface_volume", f.surface_volume);
        p.num("relative_volume_difference", f.relative_volume_difference);
        p.integer("samples", static_cast<long long>(f.samples));
        o.raw("fidelity", p.s + "}");
    }
    o.raw("output_topology", detail::topology_json(r.output_topology));
    o.boolean("topology_matches", r.topology_matches);
    o.boolean("validated", r.validated);
    o.boolean("valid", r.valid);
    o.boolean("conforming", r.conforming);
    o.str("validity_problems", r.validity_problems);
    o.integer("hexes", static_cast<long long>(r.hexes));
    o.integer("points", static_cast<long long>(r.points));
    o.num("seconds", r.seconds);
    o.num("cpu_seconds", r.cpu_seconds);
    {  // sharp features
        JsonOut p;
        p.s = "{";
        const MeshReport::Features& f = r.features;
        p.boolean("ran", f.ran);
        p.str("source", f.source);
        p.integer("curves_found", static_cast<long long>(f.curves_found));
        p.integer("curves_preserved", static_cast<long long>(f.curves_preserved));
        p.integer("corners_found", static_cast<long long>(f.corners_found));
        p.integer("corners_matched", static_cast<long long>(f.corners_matched));
        std::string d = "[";
        for (std::size_t i = 0; i < f.curve_distance.size(); ++i) d += (i ? "," : "") + detail::json_number(f.curve_distance[i]);
        p.raw("curve_distance_relative", d + "]");
        d = "[";
        for (std::size_t i = 0; i < f.curve_target_distance.size(); ++i) d += (i ? "," : "") + detail::json_number(f.curve_target_distance[i]);
        p.raw("curve_target_distance_relative", d + "]");
        d = "[";
        for (std::size_t i = 0; i < f.curve_nodes_short.size(); ++i) d += (i ? "," : "") + std::to_string(f.curve_nodes_short[i]);
        p.raw("curve_nodes_short", d + "]");
        p.num("max_distance_relative", f.max_distance);
        p.integer("curves_within_tolerance", static_cast<long long>(f.curves_within_tolerance));
        p.num("tolerance_relative", f.tolerance);
        p.integer("nodes_backed_off", static_cast<long long>(f.nodes_backed_off));
        p.integer("hexes_over_curve", static_cast<long long>(f.hexes_over_curve));
        p.integer("hexes_over_patch", static_cast<long long>(f.hexes_over_patch));
        p.integer("hexes_curve_turn", static_cast<long long>(f.hexes_curve_turn));
        p.boolean("reverted", f.reverted);
        p.num("seconds", f.seconds);
        o.raw("features", p.s + "}");
    }
    {  // quality stage steps
        JsonOut p;
        p.s = "{";
        const MeshReport::Smoothing& m = r.smoothing;
        std::string a = "[";
        for (std::size_t i = 0; i < m.steps.size(); ++i) {
            const MeshReport::SmoothingStep& st = m.steps[i];
            JsonOut q;
            q.s = "{";
            q.str("name", st.name);
            q.boolean("ran", st.ran);
            q.num("min", st.min);
            q.num("mean", st.mean);
            q.integer("inverted", static_cast<long long>(st.inverted));
            q.integer("below_0_2", static_cast<long long>(st.below_0_2));
            q.integer("below_0_5", static_cast<long long>(st.below_0_5));
            q.num("seconds", st.seconds);
            q.num("cpu_seconds", st.cpu_seconds);
            a += (i ? "," : "") + q.s + "}";
        }
        p.raw("steps", a + "]");
        p.integer("vertices_fitted", static_cast<long long>(m.vertices_fitted));
        p.boolean("fit_reverted", m.fit_reverted);
        p.integer("hexes_pillowed", static_cast<long long>(m.hexes_pillowed));
        p.integer("hexes_untangled", static_cast<long long>(m.hexes_untangled));
        p.integer("vertices_moved", static_cast<long long>(m.vertices_moved));
        p.integer("locked_vertices", static_cast<long long>(m.locked_vertices));
        p.integer("off_surface_vertices", static_cast<long long>(m.off_surface_vertices));
        p.num("deviation_before", m.deviation_before);
        p.num("deviation_after", m.deviation_after);
        p.boolean("time_budget_hit", m.time_budget_hit);
        o.raw("smoothing", p.s + "}");
    }
    return o.s + "}\n";
}

/// A few lines for the terminal.
inline std::string summary_text(const MeshReport& r) {
    std::string s;
    auto fmt = [](double x, int d = 4) { return detail::general_number(x, d); };
    s += "hexgen: " + r.input_name + ": " + (r.ok ? "ok" : "FAILED: " + r.message) + ", " + std::to_string(r.hexes) +
         " hexes, " + fmt(r.seconds, 3) + " s (" + fmt(r.cpu_seconds, 3) + " CPU-s)\n";
    for (const auto& st : r.stages)
        s += "  " + st.name + ": " + fmt(st.seconds, 3) + " s (" + fmt(st.cpu_seconds, 3) + " CPU-s), " + std::to_string(st.hexes) + " hexes" +
             (st.cells ? ", " + std::to_string(st.cells) + " cells" : std::string()) + (st.ok ? "" : " FAILED") + (st.message.empty() ? "" : " (" + st.message + ")") + "\n";
    if (r.quality.count)
        s += "  scaled Jacobian: min " + fmt(r.quality.min) + ", mean " + fmt(r.quality.mean) + ", < 0: " +
             std::to_string(r.quality.below_0) + ", < 0.2: " + std::to_string(r.quality.below_0_2) + "\n";
    if (r.fidelity.computed)
        s += "  Hausdorff " + fmt(100 * r.fidelity.hausdorff_relative, 3) + "% of diagonal, mean " +
             fmt(100 * r.fidelity.mean_distance_relative, 3) + "%, volume difference " +
             fmt(100 * r.fidelity.relative_volume_difference, 3) + "%\n";
    if (r.output_topology.components)
        s += "  boundary: " + std::to_string(r.output_topology.components) + " components, chi " +
             std::to_string(r.output_topology.euler_total()) + " (input " + std::to_string(r.input_topology.components) +
             ", chi " + std::to_string(r.input_topology.euler_total()) + ")" + (r.topology_matches ? "" : " MISMATCH") + "\n";
    for (const auto& t : r.topology_attempts)
        s += "  topology attempt " + t.kind + (t.levels ? " +" + std::to_string(t.levels) : std::string()) +
             (t.kind == "local" ? " (" + std::to_string(t.refine_points) + " points)" : std::string()) + ": " +
             std::to_string(t.cells) + " cells, core chi " + std::to_string(t.core_euler) +
             (t.restored ? " (topology restored)" : "") + (t.meshed ? ", final chi " + std::to_string(t.final_euler) : std::string()) + ", " + fmt(t.seconds, 3) +
             " s, " + t.outcome + "\n";
    if (r.features.ran)
        s += "  features: " + std::to_string(r.features.curves_preserved) + " of " + std::to_string(r.features.curves_found) +
             " curves preserved (" + std::to_string(r.features.curves_within_tolerance) + " within " +
             fmt(100 * r.features.tolerance, 3) + "%, max " + fmt(100 * r.features.max_distance, 3) + "% of diagonal), " +
             std::to_string(r.features.corners_matched) + " of " + std::to_string(r.features.corners_found) + " corners" +
             (r.features.reverted ? ", REVERTED (would invert hexes)" : "") + "\n";
    for (const auto& w : r.warnings) s += "  warning: " + w + "\n";
    return s;
}

HEXGEN_NAMESPACE_END
