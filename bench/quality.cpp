// Quality-improvement stage on a ~100k-hex sphere mesh (uniform core + projected buffer layer, built here):
//   BM_improve_sphere/threads   improve_quality (untangle + flow + optimisation + polish), target < 2 s on 2 threads
//   BM_untangle_sphere/threads  untangle after a random perturbation that inverts a few hundred hexes
// Counters: hexes, min/mean scaled Jacobian after, inverted after.
#include <benchmark/benchmark.h>

#include <hexgen/quality/improve.hpp>
#include <hexgen/quality/untangle.hpp>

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
}  // namespace
