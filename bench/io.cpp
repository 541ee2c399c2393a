// Hex-mesh I/O throughput on a generated 100^3 grid (1,000,000 hexes, 1,030,301 points, "region" and
// "level" attributes, 60,000 boundary quads). Bytes processed = the file size, so the MB/s column is disk
// throughput (wall clock: UseRealTime, since the scaled Jacobian runs on worker threads). Files go to
// /tmp. Target: binary VTU writing >= 200 MB/s.
//   ./bench/bench_io --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include <filesystem>
#include <hexgen/io/read_mesh.hpp>
#include <hexgen/io/write_mesh.hpp>

using namespace hexgen;

namespace {

const HexMesh& grid() {
    static const HexMesh mesh = [] {
        const int n = 100;
        HexMesh m;
        m.points.reserve(std::size_t(n + 1) * (n + 1) * (n + 1));
        for (int k = 0; k <= n; ++k)
            for (int j = 0; j <= n; ++j)
                for (int i = 0; i <= n; ++i) m.points.emplace_back(i * 0.01, j * 0.01 + 1e-3 * i, k * 0.01);
        auto id = [&](int i, int j, int k) { return (k * (n + 1) + j) * (n + 1) + i; };
        std::vector<std::int32_t> region, level;
        m.hexes.reserve(std::size_t(n) * n * n);
        for (int k = 0; k < n; ++k)
            for (int j = 0; j < n; ++j)
                for (int i = 0; i < n; ++i) {
                    m.hexes.push_back({id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k), id(i, j, k + 1),
                                       id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)});
                    region.push_back(1 + (i >= n / 2));
                    level.push_back(k % 7);
                }
        m.cell_attributes["region"] = std::move(region);
        m.cell_attributes["level"] = std::move(level);
        compute_boundary(m);
        return m;
    }();
    return mesh;
}

void write_bench(benchmark::State& state, const char* file, WriteOptions options) {
    const HexMesh& m = grid();
    options.threads = 0;
    const std::filesystem::path path = std::filesystem::path("/tmp") / file;
    write_mesh(m, path, options);  // warm-up: page cache, allocator
    std::uint64_t bytes = 0;
    for (auto _ : state) {
        write_mesh(m, path, options);
        bytes += std::filesystem::file_size(path);
    }
    state.SetBytesProcessed(static_cast<std::int64_t>(bytes));
    state.counters["MB"] = static_cast<double>(std::filesystem::file_size(path)) / 1e6;
    state.counters["hexes"] = m.num_hexes();
}

void BM_write_vtu(benchmark::State& s) { write_bench(s, "hexgen_bench_io.vtu", {}); }
void BM_write_vtu_no_sj(benchmark::State& s) {
    WriteOptions o;
    o.scaled_jacobian = false;
    write_bench(s, "hexgen_bench_io_nosj.vtu", o);
}
void BM_write_vtu_ascii(benchmark::State& s) {
    WriteOptions o;
    o.ascii = true;
    write_bench(s, "hexgen_bench_io_ascii.vtu", o);
}
void BM_write_vtk(benchmark::State& s) { write_bench(s, "hexgen_bench_io.vtk", {}); }
void BM_write_msh41(benchmark::State& s) { write_bench(s, "hexgen_bench_io.msh", {}); }
void BM_write_msh41_ascii(benchmark::State& s) {
    WriteOptions o;
    o.ascii = true;
    write_bench(s, "hexgen_bench_io_ascii.msh", o);
}

void read_bench(benchmark::State& state, const char* file, WriteOptions options) {
    const std::filesystem::path path = std::filesystem::path("/tmp") / file;
    write_mesh(grid(), path, options);
    const auto size = std::filesystem::file_size(path);
    std::uint64_t bytes = 0;
    for (auto _ : state) {
        HexMesh m = read_mesh(path);
        benchmark::DoNotOptimize(m.hexes.data());
        if (m.num_hexes() != grid().num_hexes()) state.SkipWithError("wrong hex count");
        bytes += size;
    }
    state.SetBytesProcessed(static_cast<std::int64_t>(bytes));
    state.counters["MB"] = static_cast<double>(size) / 1e6;
}
void BM_read_vtu(benchmark::State& s) { read_bench(s, "hexgen_bench_io_read.vtu", {}); }
void BM_read_msh41(benchmark::State& s) { read_bench(s, "hexgen_bench_io_read.msh", {}); }

}  // namespace

BENCHMARK(BM_write_vtu)->Name("BM_write/vtu")->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_write_vtu_no_sj)->Name("BM_write/vtu_no_sj")->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_write_vtu_ascii)->Name("BM_write/vtu_ascii")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_write_vtk)->Name("BM_write/vtk")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_write_msh41)->Name("BM_write/msh41")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_write_msh41_ascii)->Name("BM_write/msh41_ascii")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_read_vtu)->Name("BM_read/vtu")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_read_msh41)->Name("BM_read/msh41")->Unit(benchmark::kMillisecond)->UseRealTime();
