// SurfaceIndex speed: index build, batch closest points and signed distances (2 threads) for query points
// within 2% of the diagonal from the surface, and brute force (one thread, a few points) for scale.
//   ./bench/bench_surface_index --benchmark_counters_tabular=true
// Targets: closest point >= 2,000,000 queries/s on 2 threads; signed distance (fast winding number)
// >= 300,000 queries/s; building the index for igea.ply (268k triangles) < 0.3 s.
// items_per_second is wall time (UseRealTime). On a loaded machine it is far below what 2 idle cores give, so
// every benchmark also reports per_cpu_s = items per CPU second of the whole process (all threads, from
// CLOCK_PROCESS_CPUTIME_ID around the timed loop) and idle_2t = 2 x per_cpu_s, the rate 2 idle cores would give
// if the work scales (the batches are split in two equal blocks). For BM_build, cpu_s is the process CPU time
// of one build.
#include <benchmark/benchmark.h>
#include <time.h>

#include <filesystem>
#include <map>
#include <memory>
#include <random>
#include <string>

#include "../tests/geometry/model_loader.hpp"
#include "hexgen/geometry/surface_index.hpp"

using namespace hexgen;

namespace {

double process_cpu_seconds() {
    timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

/// per_cpu_s and idle_2t counters from the items processed and the process CPU seconds they took.
void cpu_counters(benchmark::State& st, double items, double cpu) {
    st.counters["per_cpu_s"] = items / cpu;
    st.counters["idle_2t"] = 2 * items / cpu;
}

const SurfaceMesh* model(const std::string& name) {
    static std::map<std::string, std::unique_ptr<SurfaceMesh>> cache;
    auto it = cache.find(name);
    if (it != cache.end()) return it->second.get();
    const std::filesystem::path p = std::filesystem::path(HEXGEN_DATA_DIR) / name;
    std::unique_ptr<SurfaceMesh> m;
    if (std::filesystem::exists(p)) m = std::make_unique<SurfaceMesh>(hexgen_test::load_model(p.string()));
    return (cache[name] = std::move(m)).get();
}

const SurfaceIndex* index_of(const std::string& name, bool seeded = false) {
    static std::map<std::string, std::unique_ptr<SurfaceIndex>> cache;
    const std::string key = name + (seeded ? "+seed" : "");
    auto it = cache.find(key);
    if (it != cache.end()) return it->second.get();
    const SurfaceMesh* m = model(name);
    std::unique_ptr<SurfaceIndex> idx;
    if (m) idx = std::make_unique<SurfaceIndex>(*m, SurfaceIndexOptions{.threads = 2, .seed_with_nearest_vertex = seeded});
    return (cache[key] = std::move(idx)).get();
}

/// Points within 2% of the diagonal from the surface: random surface points moved by up to 2% in a random
/// direction.
std::vector<Point> near_points(const SurfaceIndex& idx, std::size_t n) {
    std::mt19937_64 rng(99);
    std::uniform_real_distribution<double> U(0, 1), S(-0.02, 0.02);
    const SurfaceMesh& s = idx.surface();
    std::uniform_int_distribution<Index> T(0, s.num_triangles() - 1);
    std::vector<Point> pts(n);
    for (auto& p : pts) {
        const Tri& t = s.triangles[T(rng)];
        double u = U(rng), v = U(rng);
        if (u + v > 1) {
            u = 1 - u;
            v = 1 - v;
        }
        const Point q = s.points[t[0]] + u * (s.points[t[1]] - s.points[t[0]]) + v * (s.points[t[2]] - s.points[t[0]]);
        p = q + S(rng) * idx.diagonal() * Vec3(U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.5).normalized();
    }
    return pts;
}

void BM_build(benchmark::State& st, const std::string& name) {
    const SurfaceMesh* m = model(name);
    if (!m) {
        st.SkipWithError("data not found");
        return;
    }
    const double c0 = process_cpu_seconds();
    for (auto _ : st) {
        SurfaceIndex idx(*m, SurfaceIndexOptions{.threads = 2});
        benchmark::DoNotOptimize(idx.diagonal());
    }
    st.SetItemsProcessed(st.iterations() * m->num_triangles());
    st.counters["triangles"] = m->num_triangles();
    st.counters["cpu_s"] = (process_cpu_seconds() - c0) / static_cast<double>(st.iterations());
}

// Runs `query(points, out)` over `count` points near the surface of `idx` and reports points per
// second and per CPU-second: the shared body of the batched query benchmarks.
template <class Out, class Query>
void run_point_query(benchmark::State& st, const SurfaceIndex* idx, std::size_t count, Query query) {
    if (!idx) {
        st.SkipWithError("data not found");
        return;
    }
    const std::vector<Point> pts = near_points(*idx, count);
    std::vector<Out> out(pts.size());
    const double c0 = process_cpu_seconds();
    for (auto _ : st) {
        query(*idx, pts, out);
        benchmark::DoNotOptimize(out.data());
    }
    st.SetItemsProcessed(st.iterations() * static_cast<std::int64_t>(pts.size()));
    cpu_counters(st, static_cast<double>(st.iterations()) * static_cast<double>(pts.size()), process_cpu_seconds() - c0);
}

void BM_closest_point(benchmark::State& st, const std::string& name, bool seeding) {
    run_point_query<ClosestPoint>(st, index_of(name, seeding), 200000,
                                  [](const SurfaceIndex& idx, const auto& pts, auto& out) { idx.closest_points(pts, out, 2); });
}

void BM_signed_distance(benchmark::State& st, const std::string& name) {
    run_point_query<double>(st, index_of(name), 50000,
                            [](const SurfaceIndex& idx, const auto& pts, auto& out) { idx.signed_distances(pts, out, 2); });
}

void BM_winding_number(benchmark::State& st, const std::string& name) {
    run_point_query<double>(st, index_of(name), 50000,
                            [](const SurfaceIndex& idx, const auto& pts, auto& out) { idx.winding_numbers(pts, out, 2); });
}

void BM_brute_force(benchmark::State& st, const std::string& name) {
    const SurfaceIndex* idx = index_of(name);
    if (!idx) {
        st.SkipWithError("data not found");
        return;
    }
    const std::vector<Point> pts = near_points(*idx, 20);
    const SurfaceMesh& s = idx->surface();
    for (auto _ : st) {
        for (const Point& p : pts) {
            double best = std::numeric_limits<double>::infinity();
            for (const Tri& t : s.triangles)
                best = std::min(best, closest_point_on_triangle(p, s.points[t[0]], s.points[t[1]], s.points[t[2]]).distance);
            benchmark::DoNotOptimize(best);
        }
    }
    st.SetItemsProcessed(st.iterations() * static_cast<std::int64_t>(pts.size()));
}

const int registered = [] {
    for (const std::string name : {"armadillo.obj", "igea.ply"}) {
        benchmark::RegisterBenchmark(("BM_build/" + name).c_str(), BM_build, name)->Unit(benchmark::kMillisecond)->UseRealTime();
        benchmark::RegisterBenchmark(("BM_closest_point/" + name).c_str(), BM_closest_point, name, false)->Unit(benchmark::kMillisecond)->UseRealTime();
        benchmark::RegisterBenchmark(("BM_closest_point_vertex_seed/" + name).c_str(), BM_closest_point, name, true)->Unit(benchmark::kMillisecond)->UseRealTime();
        benchmark::RegisterBenchmark(("BM_signed_distance/" + name).c_str(), BM_signed_distance, name)->Unit(benchmark::kMillisecond)->UseRealTime();
        benchmark::RegisterBenchmark(("BM_winding_number/" + name).c_str(), BM_winding_number, name)->Unit(benchmark::kMillisecond)->UseRealTime();
        benchmark::RegisterBenchmark(("BM_brute_force/" + name).c_str(), BM_brute_force, name)->Unit(benchmark::kMillisecond)->UseRealTime();
    }
    return 0;
}();

}  // namespace
