// Propagation and throughput of the 2-refinement conform stage (pairing + non-manifold fix-ups + balance,
// pillowing, templates) on Tree<CubeCell> for three kinds of refinement request at growing depth:
//   point         the cells around one point, down to `depth`
//   sphere_shell  the cells crossing a sphere of radius 0.3 (unit root), down to `depth`
//   surface_band  the cells near sphere.off / bunny.obj (public data; skipped when absent), down to `depth`
// Counters: requested (splits made by the request), propagated (extra splits made by the stage: pairing,
// non-manifold, balance), out_hexes, hexes_per_s (output hexes per second of conform wall time),
// hexes_per_cpu_s (per second of process CPU time of the conform call, all threads: the figure to quote on a
// shared machine). The tree is rebuilt outside the timed region each iteration. Target: >= 1e6 output
// hexes/s on 2 threads.
//   ./bench/bench_propagation --benchmark_counters_tabular=true
// HEXGEN_BENCH_FIX_LOOKAHEAD=N sets ConformOptions::fix_lookahead_budget (0: the estimate alone, as before the
// lookahead) to measure the lookahead's cost on the same binary.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <memory>

#include <hexgen/conform/two_refinement.hpp>
#include <hexgen/geometry/surface_index.hpp>
#include <hexgen/io/read_surface.hpp>
#include <hexgen/tree/criteria.hpp>
#include <hexgen/tree/cube_cell.hpp>
#include <hexgen/tree/tree.hpp>

using namespace hexgen;

namespace {

/// CPU seconds of the whole process (all threads).
double process_cpu_seconds() {
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

Box unit_box() {
    Box b;
    b.extend(Point(0, 0, 0));
    b.extend(Point(1, 1, 1));
    return b;
}

template <class MakeTree>
void run(benchmark::State& state, MakeTree make) {
    const int threads = 2;
    std::int64_t hexes = 0, requested = 0, propagated = 0, pairing = 0, nonmanifold = 0, balance = 0;
    double conform_time = 0, conform_cpu = 0, min_sj = 1;
    for (auto _ : state) {
        state.PauseTiming();
        std::size_t req = 0;
        auto tree = make(req);
        state.ResumeTiming();
        const auto t0 = std::chrono::steady_clock::now();
        const double c0 = process_cpu_seconds();
        ConformOptions opt{.threads = threads};
        if (const char* e = std::getenv("HEXGEN_BENCH_FIX_LOOKAHEAD")) opt.fix_lookahead_budget = std::atoll(e);
        ConformResult r = conform_two_refinement(*tree, opt);
        conform_cpu += process_cpu_seconds() - c0;
        conform_time += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        benchmark::DoNotOptimize(r.mesh.hexes.data());
        hexes = r.report.hexes_out;
        requested = static_cast<std::int64_t>(req);
        propagated = r.report.propagated_splits();
        pairing = r.report.pairing_splits;
        nonmanifold = r.report.non_manifold_splits;
        balance = r.report.balance_splits;
        min_sj = r.report.min_scaled_jacobian;
        state.PauseTiming();
        tree.reset();
        state.ResumeTiming();
    }
    state.counters["requested"] = static_cast<double>(requested);
    state.counters["propagated"] = static_cast<double>(propagated);
    state.counters["pairing"] = static_cast<double>(pairing);
    state.counters["nonmanifold"] = static_cast<double>(nonmanifold);
    state.counters["balance"] = static_cast<double>(balance);
    state.counters["out_hexes"] = static_cast<double>(hexes);
    state.counters["min_sj"] = min_sj;
    state.counters["hexes_per_s"] = benchmark::Counter(static_cast<double>(hexes) * state.iterations() / conform_time);
    state.counters["hexes_per_cpu_s"] = benchmark::Counter(static_cast<double>(hexes) * state.iterations() / conform_cpu);
    state.SetComplexityN(hexes);
}

void BM_Point(benchmark::State& state) {
    const int depth = static_cast<int>(state.range(0));
    run(state, [&](std::size_t& req) {
        auto t = std::make_unique<Tree<CubeCell>>(CubeCell(unit_box(), {.margin = 0.0}), TreeOptions{.max_level = depth});
        t->refine_uniform(3);
        const Point p(0.37, 0.52, 0.61);
        req = t->refine([&](const CellView& c) {
            Box b;
            for (const Point& q : c.corners) b.extend(q);
            return (b.lo.array() <= p.array()).all() && (p.array() <= b.hi.array()).all();
        });
        return t;
    });
}

void BM_SphereShell(benchmark::State& state) {
    const int depth = static_cast<int>(state.range(0));
    run(state, [&](std::size_t& req) {
        auto t = std::make_unique<Tree<CubeCell>>(CubeCell(unit_box(), {.margin = 0.0}), TreeOptions{.max_level = depth});
        t->refine_uniform(2);
        const Point c0(0.5, 0.5, 0.5);
        req = t->refine([&](const CellView& c) { return std::abs((c.center - c0).norm() - 0.3) < 0.5 * c.diagonal; });
        return t;
    });
}

struct Model {
    SurfaceMesh surface;
    std::unique_ptr<SurfaceIndex> index;
};
const Model* model() {
    static std::unique_ptr<Model> m = [] {
        std::unique_ptr<Model> out;
        for (const char* name : {"bunny.obj", "sphere.off"}) {
            const std::filesystem::path p = std::filesystem::path(HEXGEN_DATA_DIR) / name;
            if (!std::filesystem::exists(p)) continue;
            out = std::make_unique<Model>();
            out->surface = read_surface(p);
            out->index = std::make_unique<SurfaceIndex>(out->surface);
            break;
        }
        return out;
    }();
    return m.get();
}

void BM_SurfaceBand(benchmark::State& state) {
    const Model* m = model();
    if (!m) {
        state.SkipWithError("public data not found");
        return;
    }
    const int depth = static_cast<int>(state.range(0));
    run(state, [&](std::size_t& req) {
        auto t = std::make_unique<Tree<CubeCell>>(CubeCell(m->surface.bounding_box()), TreeOptions{.max_level = depth});
        t->refine_uniform(2);
        req = t->refine(near_surface(*m->index, depth));
        return t;
    });
}

}  // namespace

BENCHMARK(BM_Point)->DenseRange(6, 12, 2)->Unit(benchmark::kMillisecond)->Complexity();
BENCHMARK(BM_SphereShell)->DenseRange(5, 8, 1)->Unit(benchmark::kMillisecond)->Complexity();
BENCHMARK(BM_SurfaceBand)->DenseRange(5, 8, 1)->Unit(benchmark::kMillisecond)->Complexity();
