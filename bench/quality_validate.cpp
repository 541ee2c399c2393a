// Speed of the mesh checks on structured grids of n^3 hexes with perturbed points:
//   BM_validate_mesh     validate_mesh (face matching, boundary topology, volumes, hanging-node search)
//   BM_summarize_quality summarize_quality (scaled Jacobian + edge ratio statistics)
// Target: 1e6 hexes validated in a few seconds on 2 cores. Run:
//   ./bench/bench_quality_validate --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include <random>

#include <hexgen/conform/validate.hpp>
#include <hexgen/quality/quality_summary.hpp>

namespace {
hexgen::HexMesh perturbed_grid(int n) {
    hexgen::HexMesh m;
    auto id = [n](int i, int j, int k) { return i + (n + 1) * (j + (n + 1) * k); };
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> u(-0.15, 0.15);
    for (int k = 0; k <= n; ++k)
        for (int j = 0; j <= n; ++j)
            for (int i = 0; i <= n; ++i) m.points.emplace_back(i + u(rng), j + u(rng), k + u(rng));
    m.hexes.reserve(static_cast<std::size_t>(n) * n * n);
    for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i)
                m.hexes.push_back({id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k), id(i, j, k + 1),
                                   id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)});
    return m;
}
}  // namespace

static void BM_validate_mesh(benchmark::State& state) {
    const hexgen::HexMesh m = perturbed_grid(static_cast<int>(state.range(0)));
    hexgen::ValidateOptions o;
    o.threads = static_cast<int>(state.range(1));
    bool ok = true;
    for (auto _ : state) {
        const hexgen::MeshValidity v = hexgen::validate_mesh(m, o);
        ok = ok && v.ok();
        benchmark::DoNotOptimize(v.hex_volume);
    }
    if (!ok) state.SkipWithError("perturbed grid reported invalid");
    state.counters["hexes"] = static_cast<double>(m.hexes.size());
    state.counters["hexes/s"] = benchmark::Counter(static_cast<double>(m.hexes.size()), benchmark::Counter::kIsIterationInvariantRate);
    state.SetComplexityN(static_cast<benchmark::IterationCount>(m.hexes.size()));
}
BENCHMARK(BM_validate_mesh)
    ->ArgsProduct({{25, 50, 100}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

static void BM_summarize_quality(benchmark::State& state) {
    const hexgen::HexMesh m = perturbed_grid(static_cast<int>(state.range(0)));
    for (auto _ : state) {
        const hexgen::QualitySummary q = hexgen::summarize_quality(m, static_cast<int>(state.range(1)));
        benchmark::DoNotOptimize(q.mean);
    }
    state.counters["hexes"] = static_cast<double>(m.hexes.size());
    state.counters["hexes/s"] = benchmark::Counter(static_cast<double>(m.hexes.size()), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_summarize_quality)->ArgsProduct({{50, 100}, {1, 2}})->Unit(benchmark::kMillisecond)->UseRealTime();
