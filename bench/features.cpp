// Sharp-feature benchmark: hexgen::mesh() on the CAD models with features off and with --features auto
// (MeshOptions::features.mode = detect), default size, 2 threads. The target is checked here, not in the
// tests: the whole pipeline with features takes at most 1.5x the time without (compare the pairs
// plain/<model> and features/<model>; the features runs report the ratio to the last plain run of the same
// model as the counter time_ratio). Other counters: hexes, min SJ, curves found / preserved / within 0.2%,
// corners found / matched, largest curve <-> chain distance (% of the diagonal), seconds of the feature stage.
//   ./bench/bench_features --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include <hexgen/io/read_surface.hpp>
#include <hexgen/pipeline/mesh.hpp>

#include <chrono>
#include <filesystem>
#include <map>
#include <string>

namespace {

std::map<std::string, double>& plain_seconds() {
    static std::map<std::string, double> m;
    return m;
}

void BM_mesh(benchmark::State& state, const char* model, bool features) {
    const std::filesystem::path path = std::filesystem::path(HEXGEN_DATA_DIR) / model;
    if (!std::filesystem::exists(path)) {
        state.SkipWithError("public data not found");
        return;
    }
    const hexgen::SurfaceMesh surface = hexgen::read_surface(path);
    hexgen::MeshOptions opt;
    opt.threads = 2;
    opt.fidelity = false;
    opt.validate = false;
    if (features) opt.features.mode = hexgen::MeshOptions::Features::Mode::detect;
    hexgen::MeshResult r;
    double seconds = 0;
    for (auto _ : state) {
        const auto t0 = std::chrono::steady_clock::now();
        r = hexgen::try_mesh(surface, opt);
        seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (!r.report.ok) {
            state.SkipWithError(r.report.message.c_str());
            return;
        }
        benchmark::DoNotOptimize(r.mesh.points.data());
    }
    state.counters["hexes"] = static_cast<double>(r.mesh.hexes.size());
    state.counters["min_SJ"] = r.report.quality.min;
    if (!features) {
        plain_seconds()[model] = seconds;
        return;
    }
    const auto& f = r.report.features;
    state.counters["curves"] = static_cast<double>(f.curves_found);
    state.counters["preserved"] = static_cast<double>(f.curves_preserved);
    state.counters["within_tol"] = static_cast<double>(f.curves_within_tolerance);
    state.counters["corners"] = static_cast<double>(f.corners_found);
    state.counters["corners_ok"] = static_cast<double>(f.corners_matched);
    state.counters["max_dist_pct"] = 100 * f.max_distance;
    state.counters["t_features"] = f.seconds;
    state.counters["reverted"] = f.reverted ? 1 : 0;
    const auto it = plain_seconds().find(model);
    if (it != plain_seconds().end() && it->second > 0) state.counters["time_ratio"] = seconds / it->second;
}

}  // namespace

#define HEXGEN_FEATURE_BENCH(name, file)                                                                  \
    BENCHMARK_CAPTURE(BM_mesh, plain_##name, file, false)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime(); \
    BENCHMARK_CAPTURE(BM_mesh, features_##name, file, true)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime()

HEXGEN_FEATURE_BENCH(fandisk, "fandisk.obj");
HEXGEN_FEATURE_BENCH(joint, "joint.off");
HEXGEN_FEATURE_BENCH(part, "part.off");
HEXGEN_FEATURE_BENCH(anchor_dense, "anchor_dense.off");
HEXGEN_FEATURE_BENCH(pinion, "pinion.off");
HEXGEN_FEATURE_BENCH(hook, "hook.stl");
