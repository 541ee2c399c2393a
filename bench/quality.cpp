// Quality-improvement stage on a ~100k-hex sphere mesh (uniform core + projected buffer layer, built here):
//   BM_improve_sphere/threads   improve_quality (untangle + flow + optimisation + polish), target < 2 s on 2 threads
//   BM_untangle_sphere/threads  untangle after a random perturbation that inverts a few hundred hexes
//   BM_improve_bunny/threads    the pipeline's smoothing (SmoothStage settings: untangle, surface fit, flow,
//                               optimisation, max-min sweep, patch optimisation, polish, mean ascent, repair) on the bunny's
//                               96k-hex mesh before smoothing (pipeline up to the buffer layer, default options);
//                               target < 2 s on 2 threads. Counters: cpu_s (CPU seconds, all threads: the machine
//                               is shared, so wall time alone misleads) and per-step CPU seconds (c_<step>).
// Counters: hexes, min/mean scaled Jacobian after, inverted after.
#include <benchmark/benchmark.h>

#include <hexgen/io/read_surface.hpp>
#include <hexgen/pipeline/mesh.hpp>
#include <hexgen/quality/improve.hpp>
#include <hexgen/quality/untangle.hpp>

#include <chrono>
#include <ctime>
#include <filesystem>
#include <memory>
#include <random>

#include "../tests/quality/test_smooth_support.hpp"

namespace {
using namespace hexgen;
const HexMesh& sphere_mesh() {
    static const HexMesh m =
        hexgen_test::build_buffer_mesh(hexgen_test::SphereSurface{}, 0.036, Point(-1.1, -1.1, -1.1), Point(1.1, 1.1, 1.1), 1);
    return m;
}

void BM_improve_sphere(benchmark::State& state) {
    const HexMesh& base = sphere_mesh();
    ImproveReport r;
    for (auto _ : state) {
        state.PauseTiming();
        HexMesh m = base;
        state.ResumeTiming();
        ImproveOptions o;
        o.threads = static_cast<int>(state.range(0));
        r = improve_quality(m, hexgen_test::SphereSurface{}, o);
        benchmark::DoNotOptimize(m.points.data());
    }
    state.counters["hexes"] = static_cast<double>(base.hexes.size());
    state.counters["min_before"] = r.before.min;
    state.counters["min_after"] = r.after.min;
    state.counters["mean_after"] = r.after.mean;
    state.counters["inverted_after"] = r.inverted_remaining;
}
BENCHMARK(BM_improve_sphere)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);

void BM_untangle_sphere(benchmark::State& state) {
    HexMesh base = sphere_mesh();
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-0.045, 0.045);
    detail::SmoothTopology t = detail::build_topology(base);
    for (Index v = 0; v < base.num_points(); ++v)
        if (!t.on_boundary[v] && v % 50 == 0) base.points[v] += Vec3(u(rng), u(rng), u(rng));
    UntangleReport r;
    for (auto _ : state) {
        state.PauseTiming();
        HexMesh m = base;
        state.ResumeTiming();
        UntangleOptions o;
        o.threads = static_cast<int>(state.range(0));
        r = untangle(m, hexgen_test::SphereSurface{}, o);
        benchmark::DoNotOptimize(m.points.data());
    }
    state.counters["hexes"] = static_cast<double>(base.hexes.size());
    state.counters["inverted_before"] = r.inverted_before;
    state.counters["inverted_after"] = r.inverted_remaining;
}
BENCHMARK(BM_untangle_sphere)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);

// The pipeline's mesh and surface index right before the smoothing stage (captured by a last stage).
struct Captured {
    HexMesh mesh;
    std::shared_ptr<SurfaceIndex> index;  // the pipeline state shares it
    std::vector<std::uint8_t> locked;
};
Captured& captured() {
    static Captured c;
    return c;
}
struct CaptureStage {
    static const char* name() { return "capture"; }
    static MeshStage completes() { return MeshStage::final; }
    static bool is_prefix() { return false; }
    template <class State>
    void run(State& s, StageReport&) const {
        captured().mesh = s.mesh;
        captured().locked = s.locked;
        captured().index = std::move(s.index);
    }
};
const Captured* bunny_before_smoothing() {
    static bool done = false;
    if (!done) {
        done = true;
        const std::filesystem::path path = std::filesystem::path(HEXGEN_DATA_DIR) / "bunny.obj";
        if (!std::filesystem::exists(path)) return nullptr;
        const SurfaceMesh surface = read_surface(path);
        MeshOptions opt;
        opt.threads = 2;
        opt.fidelity = false;
        opt.validate = false;
        Pipeline<CubeCell, IndexStage, TreeStage, ConformStage<TwoRefinement>, CoreStage, BufferStage, FeatureLockStage,
                 CaptureStage> p;
        (void)p.run(surface, opt);
    }
    return captured().index ? &captured() : nullptr;
}

void BM_improve_bunny(benchmark::State& state) {
    const Captured* c = bunny_before_smoothing();
    if (!c) {
        state.SkipWithError("public data not found");
        return;
    }
    ImproveReport r;
    double cpu = 0.0;
    for (auto _ : state) {
        state.PauseTiming();
        HexMesh m = c->mesh;
        ImproveOptions o = SmoothStage{}.improve;
        o.threads = static_cast<int>(state.range(0));
        if (!c->locked.empty()) {
            o.locked = c->locked;
            o.feature_angle_deg = 180.0;
        }
        state.ResumeTiming();
        const std::clock_t c0 = std::clock();
        r = improve_quality(m, *c->index, o);
        cpu += static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
        benchmark::DoNotOptimize(m.points.data());
    }
    state.counters["hexes"] = static_cast<double>(c->mesh.hexes.size());
    state.counters["cpu_s"] = cpu / static_cast<double>(state.iterations());
    state.counters["min_before"] = r.before.min;
    state.counters["min_after"] = r.after.min;
    state.counters["mean_after"] = r.after.mean;
    state.counters["inverted_after"] = r.inverted_remaining;
    const std::pair<const char*, const ImproveStep*> steps[] = {
        {"c_untangle", &r.untangle}, {"c_fit", &r.fit}, {"c_flow", &r.flow}, {"c_optimize", &r.optimize},
        {"c_max_min", &r.max_min}, {"c_patch", &r.patch}, {"c_polish", &r.polish}, {"c_mean", &r.mean},
        {"c_repair", &r.final_repair}};
    for (const auto& [name, st] : steps) state.counters[name] = st->cpu_seconds;
    state.counters["flow_active"] = r.flow_report.active_vertices;
    state.counters["flow_moves"] = r.flow_report.moves;
    state.counters["polish_active"] = r.polish_report.active_vertices;
    state.counters["polish_moves"] = r.polish_report.moves;
    state.counters["patches"] = r.patch_report.patches;
    state.counters["opt_visits"] = r.optimize_report.visits;
}
BENCHMARK(BM_improve_bunny)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);
}  // namespace
