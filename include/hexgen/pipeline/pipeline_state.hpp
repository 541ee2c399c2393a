// hexgen/pipeline/pipeline_state.hpp
// What the pipeline stages share: PipelineState<CellPolicy> (surface, options, index, tree, mesh, report)
// and MeshResult, the pipeline's output (mesh + report).
#pragma once
#include <chrono>
#include <cstdint>
#include <ctime>
#include <memory>
#include <vector>

#include "../core/hex_mesh.hpp"
#include "../core/surface_mesh.hpp"
#include "../features/feature_set.hpp"
#include "../geometry/surface_index.hpp"
#include "../quality/curve_slide.hpp"
#include "../tree/tree.hpp"
#include "options.hpp"
#include "report.hpp"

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
    std::shared_ptr<SurfaceIndex> index;  ///< set by IndexStage; one given before the run is reused (its diagnostics
                                          ///< must then be in report.input / input_topology / repairs)
    std::unique_ptr<Tree<CellPolicyT>> tree;
    HexMesh mesh;
    MeshReport report;
    std::vector<std::uint8_t> locked;  ///< per mesh vertex, 1 = the smoothing never moves it (feature vertices
                                       ///< put there by FeatureLockStage); empty = none
    CurveSlide feature_slide;          ///< the locked chain nodes that slide along their curve in the smoothing
                                       ///< (FeatureLockStage, quality/curve_slide.hpp); empty = none
    FeatureChains feature_chains;      ///< the chains FeatureLockStage placed (mesh vertex ids), which the final
                                       ///< FeatureStage keeps; empty = none
    bool feature_pillowed = false;     ///< SmoothStage pillowed hexes the chains held flat: the final FeatureStage keeps
                                       ///< feature_chains (a new search would run through the copies)
    // progress of a run in steps (Pipeline::start / advance / finish)
    std::size_t next_stage = 0;  ///< index of the next stage to run
    bool stopped = false;        ///< a stage failed or options.stop_after was reached
    std::chrono::steady_clock::time_point started{};
    std::clock_t cpu_started = 0;
};

namespace detail {
inline double pipeline_seconds(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}
}  // namespace detail

HEXGEN_NAMESPACE_END
