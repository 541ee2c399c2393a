// Surface reader throughput (bytes_per_second) on the public data: armadillo.obj (4 MB text),
// igea.ply (5 MB binary), stanford-bunny.obj, dragon_vrip_res3.ply (ascii), pig.stl (binary, welding),
// plus diagnose_surface on igea.ply (270k triangles). Files are read from memory so the numbers are
// parse speed; a benchmark is skipped when its file is missing. Target: armadillo.obj well under 0.2 s.
#include <benchmark/benchmark.h>
#include <hexgen/geometry/surface_diagnostics.hpp>
#include <hexgen/io/read_surface.hpp>

#include <filesystem>
#include <string>

namespace {

std::string load(const char* name) {
    const std::filesystem::path p = std::filesystem::path(HEXGEN_DATA_DIR) / name;
    if (!std::filesystem::exists(p)) return {};
    return hexgen::detail::read_file_bytes(p);
}

void read_bench(benchmark::State& state, const char* name, const char* format) {
    const std::string bytes = load(name);
    if (bytes.empty()) {
        state.SkipWithError("data file not found");
        return;
    }
    std::int64_t tris = 0;
    for (auto _ : state) {
        hexgen::SurfaceMesh m = hexgen::read_surface_from_memory(bytes, format, name);
        tris = m.num_triangles();
        benchmark::DoNotOptimize(m.points.data());
    }
    state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(bytes.size()));
    state.counters["triangles"] = static_cast<double>(tris);
}

void BM_read_armadillo_obj(benchmark::State& s) { read_bench(s, "armadillo.obj", "obj"); }
void BM_read_stanford_bunny_obj(benchmark::State& s) { read_bench(s, "stanford-bunny.obj", "obj"); }
void BM_read_igea_ply_binary(benchmark::State& s) { read_bench(s, "igea.ply", "ply"); }
void BM_read_dragon_ply_ascii(benchmark::State& s) { read_bench(s, "dragon_vrip_res3.ply", "ply"); }
void BM_read_pig_stl_binary(benchmark::State& s) { read_bench(s, "pig.stl", "stl"); }
void BM_read_cheese_off(benchmark::State& s) { read_bench(s, "cheese.off", "off"); }

void BM_read_surface_file_armadillo(benchmark::State& state) {
    const std::filesystem::path p = std::filesystem::path(HEXGEN_DATA_DIR) / "armadillo.obj";
    if (!std::filesystem::exists(p)) {
        state.SkipWithError("data file not found");
        return;
    }
    for (auto _ : state) benchmark::DoNotOptimize(hexgen::read_surface(p).points.data());
    state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) *
                            static_cast<std::int64_t>(std::filesystem::file_size(p)));
}

void BM_diagnose_igea(benchmark::State& state) {
    const std::string bytes = load("igea.ply");
    if (bytes.empty()) {
        state.SkipWithError("data file not found");
        return;
    }
    const hexgen::SurfaceMesh m = hexgen::read_surface_from_memory(bytes, "ply", "igea.ply");
    hexgen::SurfaceDiagnosticsOptions opt;
    opt.threads = static_cast<int>(state.range(0));
    opt.self_intersections = state.range(1) != 0;
    for (auto _ : state) benchmark::DoNotOptimize(hexgen::diagnose_surface(m, opt).num_edges);
    state.counters["triangles"] = m.num_triangles();
}

}  // namespace

BENCHMARK(BM_read_armadillo_obj)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_read_surface_file_armadillo)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_read_stanford_bunny_obj)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_read_igea_ply_binary)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_read_dragon_ply_ascii)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_read_pig_stl_binary)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_read_cheese_off)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_diagnose_igea)->Args({1, 0})->Args({1, 1})->Args({2, 1})->Unit(benchmark::kMillisecond);
