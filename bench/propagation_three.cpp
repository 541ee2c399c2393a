// bench_propagation_three: node-marking 3-refinement (with face completion) and the pillowed variant on an
// n^3 grid of unit cubes with a digital ball of radius n/4 refined once.
#include <benchmark/benchmark.h>

#include <hexgen/conform/three_refinement.hpp>

namespace {

struct Case {
    hexgen::HexMesh mesh;
    std::vector<hexgen::Index> request;
};

Case make_case(int n) {
    Case c;
    for (int z = 0; z <= n; ++z)
        for (int y = 0; y <= n; ++y)
            for (int x = 0; x <= n; ++x) c.mesh.points.emplace_back(x, y, z);
    auto id = [n](int x, int y, int z) { return static_cast<hexgen::Index>((z * (n + 1) + y) * (n + 1) + x); };
    for (int z = 0; z < n; ++z)
        for (int y = 0; y < n; ++y)
            for (int x = 0; x < n; ++x) {
                c.mesh.hexes.push_back({id(x, y, z), id(x + 1, y, z), id(x + 1, y + 1, z), id(x, y + 1, z), id(x, y, z + 1),
                                        id(x + 1, y, z + 1), id(x + 1, y + 1, z + 1), id(x, y + 1, z + 1)});
                const double dx = x + 0.5 - n / 2.0, dy = y + 0.5 - n / 2.0, dz = z + 0.5 - n / 2.0;
                if (dx * dx + dy * dy + dz * dz <= n * n / 16.0) c.request.push_back(static_cast<hexgen::Index>(c.mesh.hexes.size() - 1));
            }
    return c;
}

void BM_three_refinement(benchmark::State& st) {
    const Case c = make_case(static_cast<int>(st.range(0)));
    hexgen::ConformOptions o;
    o.compute_quality = false;
    std::int64_t out = 0, prop = 0;
    for (auto _ : st) {
        auto r = hexgen::three_refinement(c.mesh, c.request, o);
        out = r.report.hexes_out;
        prop = r.report.balance_splits;
        benchmark::DoNotOptimize(r.mesh.points.data());
    }
    st.counters["hexes_in"] = static_cast<double>(c.mesh.hexes.size());
    st.counters["hexes_out"] = static_cast<double>(out);
    st.counters["propagated"] = static_cast<double>(prop);
}
BENCHMARK(BM_three_refinement)->Arg(20)->Arg(40)->Unit(benchmark::kMillisecond);

void BM_three_refinement_pillowed(benchmark::State& st) {
    const Case c = make_case(static_cast<int>(st.range(0)));
    hexgen::ConformOptions o;
    o.compute_quality = false;
    std::int64_t out = 0, closure = 0, copies = 0;
    for (auto _ : st) {
        auto r = hexgen::three_refinement_pillowed(c.mesh, c.request, o);
        out = r.report.hexes_out;
        closure = r.report.balance_splits;
        copies = r.report.pillow_nodes;
        benchmark::DoNotOptimize(r.mesh.points.data());
    }
    st.counters["hexes_in"] = static_cast<double>(c.mesh.hexes.size());
    st.counters["hexes_out"] = static_cast<double>(out);
    st.counters["propagated"] = static_cast<double>(closure);  // closure + quality-guard growth
    st.counters["pillow_nodes"] = static_cast<double>(copies);
}
BENCHMARK(BM_three_refinement_pillowed)->Arg(20)->Arg(40)->Unit(benchmark::kMillisecond);

}  // namespace
