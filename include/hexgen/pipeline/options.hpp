// hexgen/pipeline/options.hpp
// MeshOptions: everything the one-call mesher hexgen::mesh(surface, options) can be told, with defaults
// chosen so that a typical model gives 1e4 - 1e5 hexes in about a second.
//
// Sizes: the finest cell edge is size_abs (world units) when > 0, else size x the surface's bounding-box
// diagonal; max_level >= 0 overrides both (the finest level of the tree). Cells near the surface are
// refined to the finest level where the surface error function asks for it (error_tol), and at least to
// one level coarser everywhere along the surface; the interior coarsens by 2:1 steps.
#pragma once
#include <cstddef>
#include <string>
#include <vector>

#include "../core/progress.hpp"
#include "../core/types.hpp"

HEXGEN_NAMESPACE_BEGIN

enum class TreeKind { octree, rd };
enum class ConformKind { two, three };
/// The last stage to run: tree (leaves, non-conforming), conform (conforming hex mesh of the whole tree),
/// core (after buffer-zone clearance), final (projected buffer layers and smoothing).
enum class MeshStage { tree, conform, core, final };

inline const char* to_string(TreeKind k) { return k == TreeKind::octree ? "octree" : "rd"; }
inline const char* to_string(ConformKind k) { return k == ConformKind::two ? "two" : "three"; }
inline const char* to_string(MeshStage s) {
    switch (s) {
        case MeshStage::tree: return "tree";
        case MeshStage::conform: return "conform";
        case MeshStage::core: return "core";
        default: return "final";
    }
}

struct MeshOptions {
    TreeKind tree = TreeKind::octree;       ///< octree (CubeCell) or rhombic-dodecahedral tree. Default octree.
    ConformKind conform = ConformKind::two; ///< hanging-node removal: 2-refinement or 3-refinement. Default two.
    int min_level = 2;        ///< every cell is refined at least to this level. Default 2.
    int max_level = -1;       ///< finest level; -1: derived from size / size_abs. Default -1.
    double error_tol = 0.01;  ///< surface error function tolerance (x cell size) for the finest level. Default 0.01.
    double size = 0.02;       ///< finest edge relative to the bounding-box diagonal. Default 0.02.
    double size_abs = 0.0;    ///< finest edge in world units (> 0 overrides size). Default 0 (off).
    /// Surface band (cells refined to the finest level): cells the surface may cross, and inside cells whose
    /// centre is within half their diagonal + band_margin finest edges of the surface. Default 3.
    double band_margin = 3.0;
    /// Extra levels below the finest for cells where the surface folds back inside the cell (thin walls,
    /// ears, slots), so that the core reaches into thin parts. Default 0 (such cells bring transition
    /// templates to the core boundary).
    int thin_levels = 0;
    /// Thin-part sizing: the local thickness of the solid is estimated per surface triangle (inner medial
    /// ball, boundary/local_thickness.hpp); where a thin part holds fewer than thin_cells_across finest cells,
    /// the surface band is refined by up to thin_max_levels extra levels so that thin parts keep a core (and
    /// the topology). Default on.
    bool thin_parts = true;
    /// Up to this many extra levels for thin parts (0..6). Default 1 (each level about 4x the hexes of the
    /// band in the uniform mode).
    int thin_max_levels = 1;
    double thin_cells_across = 4.0;  ///< cells wanted across a thin part. Default 4.
    /// false: the whole surface band goes to the finer level (uniform band: no transition template reaches the
    /// projected boundary; measured valid). true: only the cells near thin parts (within thin_halo) are refined
    /// (fewer hexes, but where the level change crosses the surface the buffer hexes on transition templates
    /// fold: measured on bunny 214-380 folded, 1-346 inverted after smoothing). Default false.
    bool thin_local = false;
    /// thin_local: the refinement reaches this many finest edges beyond the thin triangles. Default 4.
    double thin_halo = 4.0;
    /// thin_local: inside the surface the refined zone is about this many cells of each finer level deep
    /// (tree/criteria.hpp ThinPart::inner_margin), so the level change towards the interior lies inside the
    /// core, not at its boundary. 0: only the cells within one diagonal of the surface. Default 3.
    double thin_inner_margin = 3.0;
    /// The whole surface band at least this many levels finer than `size` asks for (uniform mode only, 0..6,
    /// with or without thin parts; the thin-part sizing may ask for more). The topology retry sets it. Default 0.
    int thin_min_levels = 0;
    /// Topology retry (try_mesh): when the core boundary after buffer-zone clearance has other components or
    /// Euler characteristics than a closed 2-manifold input (thin walls between a hole and the outside, or
    /// between two holes, left without core cells open the hole), the core is built again with the whole
    /// surface band up to this many levels finer than the run used, and the first level whose core matches is
    /// meshed to the end (measured on lever.stl: chi -2 -> -10 as the input, Hausdorff 4.7% -> 0.7%, 9x the
    /// hexes). 0: off. Default 1.
    int topology_levels = 1;
    /// Topology restoration in the core stage: when the core's boundary differs from a closed manifold input's,
    /// the clearance runs again with BufferZoneOptions::restore_topology (rule 6: the deleted hexes whose centroid
    /// is inside the surface are put back, then thinned back towards the core while that keeps the homotopy type,
    /// so the core keeps one-cell bridges through bars and walls thinner than the clearance and patches over holes
    /// it cut), and that core is kept when its topology is at least as close to the input's. The topology retry
    /// turns it on for its own attempts (the first run stays plain). Default false.
    bool topology_restore = false;
    /// Cell budget of a topology retry's tree (more: that retry is given up, the first mesh kept). Default 1e6.
    std::size_t topology_max_cells = 1'000'000;
    /// Rounds of core boundary smoothing before the projection (boundary/core_boundary_smooth.hpp); -1: the
    /// core stage's own setting (octree 0, octree with thin_local 10, RD tree 5). Measured with 10 on the octree
    /// (default options otherwise, under load): min SJ / Hausdorff fandisk 0.117 -> 0.382 / 1.40% -> 0.98%,
    /// anchor 0.123 -> 0.403 / 1.66 -> 1.09, pinion 0.170 -> 0.329 / 1.50 -> 1.03, fertility 0.281 -> 0.452 /
    /// 1.45 -> 1.08, part 0.135 -> 0.215 / 1.31 -> 1.32, but bunny 0.293 -> 0.072 / 4.36 -> 6.19, decimated-max
    /// 0.300 -> 0.264 / 1.50 -> 2.57, tetrahedron 0.542 -> 0.361 / 7.09 -> 7.51. Default -1.
    int core_smooth_rounds = -1;
    /// Topology retry, local attempts first (when > 0): the input-surface samples with no core boundary within
    /// topology_miss_reach finest edges (boundary/core_misses.hpp) get the tree refined around them only
    /// (refine_points, refine_radius), one more level per attempt, up to topology_levels; then the whole band
    /// finer. Default 0 (off: measured at 2.5 with radius 4 / 8 finest edges, no real model matched: hook chi
    /// -30 / -26 against -28, lever -14 / -8 against -10 (the band one level finer matches), cheese's misses
    /// (1e5+ samples) are not local; the level changes the local refinement brings to the surface open or close
    /// handles of their own). On the core boundary of the matching models the samples lie within about 2 finest
    /// edges (99%; up to 4 at sharp corners).
    double topology_miss_reach = 0.0;
    /// Local refinement: cells a ball of refine_radius finest edges around any of these points meets are
    /// refined refine_levels levels below the finest level (tree stage, tree/point_halo.hpp). The topology
    /// retry sets them. Default none.
    std::vector<Point> refine_points;
    int refine_levels = 0;       ///< levels below the finest level near refine_points (0..6). Default 0.
    double refine_radius = 4.0;  ///< ball radius around refine_points, in finest edges. Default 4.
    /// Sharp convex corners and creases of the input (tree/criteria_sharp.hpp): the finest cells within
    /// sharp_radius cells of them are split this many more levels (0..4), graded outward, so that the core
    /// comes that much closer to a corner the clearance would cut. 0: off. Default 0 (measured at the 0.5
    /// clearance: tetrahedron 7.25% -> 3.35% (1 level) / 2.38% (2) but min SJ 0.550 -> 0.033 / 0.065 and
    /// 2.7x / 7.3x the hexes; part 1.45% -> 3.33%, anchor 1.66% -> 3.02% with 2 inverted hexes: where the level
    /// change crosses the surface the buffer hexes on transition-template faces fold, as with thin_local).
    int sharp_levels = 0;
    double sharp_corner_defect = 1.2;  ///< a convex vertex is a corner above this angle defect (rad). Default 1.2.
    double sharp_crease_angle = 80.0;  ///< a convex edge is a crease above this normal angle (deg). Default 80.
    bool sharp_concave = true;         ///< concave creases and corners too. Default on.
    double sharp_radius = 4.0;         ///< ball radius around them in cells of each finer level. Default 4.
    /// Buffer-zone clearance factor (boundary/buffer_zone.hpp eps_factor): vertices less than clearance x the
    /// largest edge of their hexes inside the surface are cleared with their hexes. -1: the core stage's own
    /// (CoreStage::eps_octree 0.2 on the octree for closed manifold inputs without features, else the paper's 0.5). Default -1. Measured on the 18
    /// closed models (default options otherwise), Hausdorff % / min SJ at 0.5 -> 0.3 -> 0.2: igea 1.01/0.457 ->
    /// 1.04/0.442 -> 0.83/0.460, fertility 1.45/0.330 -> 0.81/0.314 -> 0.87/0.421, fandisk 0.96/0.300 ->
    /// 0.86/0.404 -> 0.66/0.492, anchor 1.66/0.385 -> 0.82/0.437 -> 1.01/0.478, part 1.45/0.157 -> 1.03/0.309 ->
    /// 0.96/0.482, pinion 1.49/0.302 -> 1.36/0.347 -> 0.78/0.450, joint 0.93 -> 0.82 -> 0.60, lever 0.46/0.217 ->
    /// 0.43/0.350 -> 0.36/0.354, hook 2.53/0.164 -> 1.94/0.235 -> 1.92/0.167, cheese 6.02/0.181 -> 5.92/0.299 ->
    /// 6.18/0.353, bunny 4.98/0.317 -> 4.62/0.350 -> 4.42/0.301, tetrahedron 7.25/0.550 -> 7.25/0.550 ->
    /// 6.01/0.525; worse: armadillo 4.90/0.304 -> 5.06/0.267 -> 5.37/0.317, spot 1.04/0.504 -> 0.90/0.493 ->
    /// 1.31/0.500, decimated-max 1.38/0.317 -> (core chi 0: the paper's clearance kept by the topology
    /// retry) -> 1.41/0.298; hex counts +1..5%. A core whose topology differs is built again at the paper's
    /// clearance first (pipeline/mesh.hpp).
    double clearance = -1.0;
    int buffer_layers = 1;    ///< 1 or 2 hex layers between the core and the surface. Default 1.
    bool smoothing = true;    ///< run the quality stage (untangle, geometric flow, optimisation). Default on.
    bool fidelity = true;     ///< measure Hausdorff distance and volume difference for the report. Default on.
    bool validate = true;     ///< run validate_mesh on the result for the report. Default on.
    int threads = 0;          ///< worker threads (<= 0: all hardware threads). Default 0.
    std::size_t max_cells = 20'000'000;  ///< cell budget of the tree; exceeding it is an error. Default 2e7.
    Progress progress{};      ///< progress / cancel callback (stage names "index", "tree", ...). Default none.
    MeshStage stop_after = MeshStage::final;  ///< last stage to run. Default final.
    // --- sharp features (features/, pipeline/stages/feature_lock_stage.hpp, feature_stage.hpp) ---------
    /// Sharp-feature preservation: feature curves become chains of mesh edges, corners mesh vertices.
    struct Features {
        enum class Mode { none, detect, file };
        Mode mode = Mode::none;     ///< none, detected by dihedral angle, or read from `file`. Default none
                                    ///< (measured with detect: bunny.obj finds 221 curves in its scan noise and
                                    ///< its min SJ drops 0.153 -> 0.087, 1.4x the CPU time; the tetrahedron keeps
                                    ///< 1 of its 4 corners; cube and sphere unchanged).
        std::string file;           ///< feature file (features/feature_file.hpp) when mode == file
        double angle_degrees = 30;  ///< detection: an edge is sharp when its faces' normals differ by more. Default 30.
        bool lock = true;           ///< place the features before the smoothing and lock them for it (FeatureLockStage);
                                    ///< off: only the final feature stage places them. try_mesh meshes again with it
                                    ///< off when the locked result is invalid. Default on.
        bool pillow = false;        ///< feature pillowing: the hexes in which a placed chain turns get a pillow
                                    ///< layer before the smoothing (FeatureLockStage::TurnPillow::after_moves when
                                    ///< the stage's own setting is off; needs `lock`). Default off (measured on
                                    ///< fandisk: no turn hexes left, but fewer curves within 0.2%; see the README).
        bool slide = false;         ///< sliding chain nodes (quality/curve_slide.hpp): the locked chain nodes slide
                                    ///< along their curve in the smoothing (those next to poor hexes too) and in the
                                    ///< final stage's passes, the octree clearance and the feature-constrained core
                                    ///< smoothing are used, and the nodes of hexes still below
                                    ///< SmoothStage::release_below are freed for a second smoothing. Default off
                                    ///< (measured: more curves within 0.2% on joint, anchor, part, pinion, a lower
                                    ///< minimum on joint, anchor, part; README "Sharp features").
        double release_below = -1;  ///< with `slide`: overrides SmoothStage::release_below (0: no release; < 0: the
                                    ///< stage's default). Default -1.
        double floor_cap = -1;      ///< with `slide`: overrides FeatureStage::slide_floor_cap (< 0: the stage's). Default -1.
        double pillow_below = -1;   ///< with `slide`: overrides SmoothStage::feature_pillow_below (0: no pillowing of
                                    ///< the hexes the chains hold flat; < 0: the stage's default). Default -1.
    };
    Features features{};      ///< sharp features. Default none.
    // ---------------------------------------------------------------------------------------------------
};

HEXGEN_NAMESPACE_END
