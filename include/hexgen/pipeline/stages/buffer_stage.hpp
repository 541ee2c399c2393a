// hexgen/pipeline/stages/buffer_stage.hpp
// BufferStage: projection of the core boundary onto the surface and the buffer layers (boundary/buffer_layer.hpp).
#pragma once
#include <string>

#include "../../boundary/buffer_layer.hpp"
#include "../pipeline_state.hpp"

HEXGEN_NAMESPACE_BEGIN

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

HEXGEN_NAMESPACE_END
