// hexgen/pipeline/pipeline.hpp
// Pipeline<CellPolicy, Stages...>: runs stage objects in order on a PipelineState, times each, stops at the
// first failure or after the stage that completes options.stop_after, then fills the report (quality,
// topology, validity, fidelity). A stage has name(), completes(), is_prefix() and run(state, stage_report).
#pragma once
#include <chrono>
#include <ctime>
#include <new>
#include <string>
#include <tuple>
#include <utility>

#include "../boundary/surface_topology.hpp"
#include "../conform/validate.hpp"
#include "../core/error.hpp"
#include "../quality/quality_summary.hpp"
#include "pipeline_state.hpp"

HEXGEN_NAMESPACE_BEGIN

template <class CellPolicyT, class... Stages>
class Pipeline {
public:
    Pipeline() = default;
    explicit Pipeline(Stages... stages) : stages_(std::move(stages)...) {}

    using State = PipelineState<CellPolicyT>;

    /// Runs the stages on surface; never throws for a failed stage (report.ok = false, report.message).
    MeshResult run(const SurfaceMesh& surface, const MeshOptions& options) const {
        State s = start(surface, options);
        advance(s, MeshStage::final);
        return finish(std::move(s));
    }

    /// A run in steps: start() prepares the state (no stage runs), advance(s, until) runs the stages not run
    /// yet up to the one that completes `until` (or to options.stop_after, or the first failure), finish()
    /// fills the report (quality, topology, validity, fidelity) and returns the result. try_mesh checks the
    /// core's topology between two advance() calls. A state may be given an index before the first advance
    /// (PipelineState::index).
    State start(const SurfaceMesh& surface, const MeshOptions& options) const {
        State s;
        s.surface = &surface;
        s.options = options;
        s.report.options = options;
        s.report.ok = true;
        s.started = std::chrono::steady_clock::now();
        s.cpu_started = std::clock();
        return s;
    }
    void advance(State& s, MeshStage until) const { advance_impl(s, until, std::index_sequence_for<Stages...>{}); }
    /// All stages have run (or the run stopped).
    bool done(const State& s) const { return s.stopped || s.next_stage >= sizeof...(Stages); }
    MeshResult finish(State&& s) const {
        if (!done(s)) advance(s, MeshStage::final);
        finish_report(s);
        s.report.seconds = detail::pipeline_seconds(s.started);
        s.report.cpu_seconds = static_cast<double>(std::clock() - s.cpu_started) / CLOCKS_PER_SEC;
        return {std::move(s.mesh), std::move(s.report)};
    }

private:
    template <std::size_t... I>
    void advance_impl(State& s, MeshStage until, std::index_sequence<I...>) const {
        bool pause = false;
        (advance_one<I>(s, until, pause), ...);
    }
    template <std::size_t I>
    void advance_one(State& s, MeshStage until, bool& pause) const {
        using Stage = std::tuple_element_t<I, std::tuple<Stages...>>;
        if (pause || s.stopped || I < s.next_stage) return;
        run_one(std::get<I>(stages_), s, s.stopped);
        s.next_stage = I + 1;
        if (!Stage::is_prefix() && Stage::completes() == until && until != MeshStage::final) pause = true;
    }

    template <class Stage>
    static void run_one(const Stage& stage, PipelineState<CellPolicyT>& s, bool& stop) {
        if (stop) return;
        StageReport st;
        st.name = Stage::name();
        const auto t = std::chrono::steady_clock::now();
        const std::clock_t c = std::clock();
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
        st.cpu_seconds = static_cast<double>(std::clock() - c) / CLOCKS_PER_SEC;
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

    static void finish_report(PipelineState<CellPolicyT>& s) {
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
            const std::clock_t c = std::clock();
            r.fidelity = measure_fidelity(s.mesh, *s.index, {.threads = s.options.threads});
            StageReport st;
            st.name = "report";
            st.seconds = detail::pipeline_seconds(t);
            st.cpu_seconds = static_cast<double>(std::clock() - c) / CLOCKS_PER_SEC;
            st.hexes = s.mesh.hexes.size();
            r.stages.push_back(st);
        }
        if (r.quality.below_0 > 0) r.warnings.push_back(std::to_string(r.quality.below_0) + " hexes have a negative scaled Jacobian");
        if (s.options.stop_after == MeshStage::final && !r.topology_matches)
            r.warnings.push_back("the mesh boundary's topology differs from the input's (components / Euler characteristics)");
    }

    std::tuple<Stages...> stages_;
};

HEXGEN_NAMESPACE_END
