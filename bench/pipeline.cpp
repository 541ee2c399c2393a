// Whole-pipeline benchmark: hexgen::mesh() on bunny.obj and armadillo.obj at sizes giving about 1e5 and
// 1e6 final hexes, on 2 threads. Counters: final hexes, peak resident memory (VmHWM of /proc/self/status,
// for the whole process so far), bytes of peak memory per final hex, min / mean scaled Jacobian, CPU seconds
// of the whole run (cpu_s, all threads) and per stage (c_<stage>) beside the wall times (t_<stage>).
// Targets (checked here, not in the tests): 1e5 hexes < 2 s, 1e6 < 20 s, < 1 KB peak memory per hex.
//   ./bench/bench_pipeline --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include <hexgen/io/read_surface.hpp>
#include <hexgen/pipeline/mesh.hpp>

#include <filesystem>
#include <fstream>
#include <string>

namespace {

double peak_rss_bytes() {
    std::ifstream f("/proc/self/status");
    std::string line;
    while (std::getline(f, line))
        if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) * 1024.0;  // kB
    return 0.0;
}

void BM_pipeline(benchmark::State& state, const char* model, double size) {
    const std::filesystem::path path = std::filesystem::path(HEXGEN_DATA_DIR) / model;
    if (!std::filesystem::exists(path)) {
        state.SkipWithError("public data not found");
        return;
    }
    const hexgen::SurfaceMesh surface = hexgen::read_surface(path);
    hexgen::MeshOptions opt;
    opt.size = size;
    opt.threads = 2;
    opt.fidelity = false;
    opt.validate = false;
    hexgen::MeshResult r;
    for (auto _ : state) {
        r = hexgen::try_mesh(surface, opt);
        if (!r.report.ok) {
            state.SkipWithError(r.report.message.c_str());
            return;
        }
        benchmark::DoNotOptimize(r.mesh.points.data());
    }
    const double hexes = static_cast<double>(r.mesh.hexes.size());
    state.counters["hexes"] = hexes;
    state.counters["peak_MB"] = peak_rss_bytes() / 1e6;
    state.counters["bytes_per_hex"] = hexes > 0 ? peak_rss_bytes() / hexes : 0;
    state.counters["min_SJ"] = r.report.quality.min;
    state.counters["mean_SJ"] = r.report.quality.mean;
    state.counters["cpu_s"] = r.report.cpu_seconds;  // all threads: the machine is shared, wall time alone misleads
    for (const auto& s : r.report.stages) {
        state.counters["t_" + s.name] = s.seconds;
        state.counters["c_" + s.name] = s.cpu_seconds;
    }
}

}  // namespace

// Sizes (relative to the diagonal, thin-part sizing on as by default) from measured hex counts: bunny 0.02 ->
// 96 k, 0.008 -> 485 k, 0.005 -> 2.25 M; armadillo 0.02 -> 37 k, 0.012 -> 272 k, 0.008 -> 1.62 M; the 1e5/1e6
// sizes below are interpolated in log-log between those (the `hexes` counter gives the real count; sizes snap
// to tree levels: armadillo 0.0155 gives the same 272 k as 0.012 (and 0.009 too), bunny 0.0065 the same 2.25 M as 0.005;
// peak memory is the process-wide high-water mark: run one benchmark per process (--benchmark_filter) for its own).
BENCHMARK_CAPTURE(BM_pipeline, bunny_1e5, "bunny.obj", 0.02)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_pipeline, armadillo_1e5, "armadillo.obj", 0.0155)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_pipeline, bunny_1e6, "bunny.obj", 0.0065)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_pipeline, armadillo_1e6, "armadillo.obj", 0.008)->Unit(benchmark::kSecond)->Iterations(1);
