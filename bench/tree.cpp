// Tree benchmarks, templated over both cell policies (CubeCell octree, RhombicCell RD tree):
//   BM_RefineBalance   error-function refinement + strong balance on bunny.obj / armadillo.obj at rising levels;
//                      counters: refine_s (refine alone), the tree's distance queries (Tree::last_refine_stats:
//                      centre_q unsigned at cell centres, stencil_q signed at new stencil points, sign_q sign only)
//   BM_Balance         balance alone on a large unbalanced tree (analytic refinement), leaves/s
//   BM_IsBalanced      the public predicate on the balanced tree
//   BM_DistanceShare   single-threaded error-function refinement on bunny.obj with a timing field wrapper:
//                      counter distance_share = time inside distance queries / refinement time; the wrapper has
//                      no batch calls, so this measures the cache (point queries) without the batch speed-up
// Run: ./bench/bench_tree --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include <hexgen/geometry/surface_index.hpp>
#include <hexgen/io/read_surface.hpp>
#include <hexgen/tree/criteria.hpp>
#include <hexgen/tree/cube_cell.hpp>
#include <hexgen/tree/rhombic_cell.hpp>
#include <hexgen/tree/tree.hpp>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <map>
#include <memory>
#include <string>

using namespace hexgen;

namespace {

const SurfaceIndex* model(const std::string& name) {
    static std::map<std::string, std::unique_ptr<SurfaceIndex>> cache;
    auto it = cache.find(name);
    if (it != cache.end()) return it->second.get();
    const std::filesystem::path p = std::filesystem::path(HEXGEN_DATA_DIR) / name;
    if (!std::filesystem::exists(p)) return nullptr;
    auto idx = std::make_unique<SurfaceIndex>(read_surface(p));
    return (cache[name] = std::move(idx)).get();
}

template <class P>
P policy_for(const Box& box) {
    if constexpr (std::is_same_v<P, CubeCell>)
        return CubeCell(box);
    else
        return RhombicCell(box, {.target_roots = 64});
}
template <class P>
constexpr int level_offset() {
    return std::is_same_v<P, CubeCell> ? 0 : -2;  // 64 RD roots ~ 2 octree levels
}

struct TorusField {
    double R = 0.6, r = 0.2;
    double signed_distance(const Point& p) const { return std::hypot(std::hypot(p.x(), p.y()) - R, p.z()) - r; }
};

template <class P>
void BM_RefineBalance(benchmark::State& state, const char* name) {
    const SurfaceIndex* index = model(name);
    if (!index) {
        state.SkipWithError("data not found");
        return;
    }
    const int level = static_cast<int>(state.range(0)) + level_offset<P>();
    std::size_t leaves = 0;
    RefineStats st;
    double refine_s = 0;
    for (auto _ : state) {
        Tree<P> tree(policy_for<P>(index->bounding_box()), TreeOptions{.max_level = level, .max_cells = 50'000'000});
        const auto t0 = std::chrono::steady_clock::now();
        tree.refine(error_function(*index, {.tolerance = 0.02}));
        refine_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        st = tree.last_refine_stats();
        tree.balance();
        leaves = tree.num_leaves();
        benchmark::DoNotOptimize(leaves);
    }
    state.counters["leaves"] = static_cast<double>(leaves);
    state.counters["refine_s"] = refine_s / static_cast<double>(state.iterations());
    state.counters["queries"] = static_cast<double>(st.unsigned_queries + st.signed_queries + st.sign_queries);
    state.counters["centre_q"] = static_cast<double>(st.unsigned_queries);
    state.counters["stencil_q"] = static_cast<double>(st.signed_queries);
    state.counters["sign_q"] = static_cast<double>(st.sign_queries);
    state.counters["leaves/s"] = benchmark::Counter(static_cast<double>(leaves) * state.iterations(), benchmark::Counter::kIsRate);
    state.SetComplexityN(static_cast<std::int64_t>(leaves));
}

/// An unbalanced tree: near-surface refinement of a torus to `level`, plus a few deep hot spots.
template <class P>
Tree<P> unbalanced(int level) {
    Box box;
    box.lo = Point::Constant(-1);
    box.hi = Point::Constant(1);
    TorusField torus;
    Tree<P> tree(policy_for<P>(box), TreeOptions{.max_level = level + 2, .max_cells = 100'000'000});
    tree.refine([&](const CellView& v) {
        if (v.level >= level) return false;
        // coarse far away, fine at the surface: |f| < half diagonal at every level gives a graded tree; skip
        // the grading (levels jump) by refining only cells whose centre is very close
        return std::abs(torus.signed_distance(v.center)) < (v.level < 2 ? 1.0 : 0.5) * v.diagonal;
    });
    return tree;
}

template <class P>
void BM_Balance(benchmark::State& state) {
    const int level = static_cast<int>(state.range(0)) + level_offset<P>();
    const Tree<P> base = unbalanced<P>(level);
    std::size_t leaves = 0, before = base.num_leaves();
    for (auto _ : state) {
        state.PauseTiming();
        Tree<P> tree = base;
        state.ResumeTiming();
        tree.balance();
        leaves = tree.num_leaves();
        benchmark::DoNotOptimize(leaves);
    }
    state.counters["leaves_in"] = static_cast<double>(before);
    state.counters["leaves_out"] = static_cast<double>(leaves);
    state.counters["leaves/s"] = benchmark::Counter(static_cast<double>(leaves) * state.iterations(), benchmark::Counter::kIsRate);
    state.SetComplexityN(static_cast<std::int64_t>(leaves));
}

template <class P>
void BM_IsBalanced(benchmark::State& state) {
    const int level = static_cast<int>(state.range(0)) + level_offset<P>();
    Tree<P> tree = unbalanced<P>(level);
    tree.balance();
    bool ok = false;
    for (auto _ : state) {
        ok = is_balanced(tree, Connect::Vertex);
        benchmark::DoNotOptimize(ok);
    }
    if (!ok) state.SkipWithError("not balanced");
    state.counters["leaves"] = static_cast<double>(tree.num_leaves());
    state.counters["leaves/s"] =
        benchmark::Counter(static_cast<double>(tree.num_leaves()) * state.iterations(), benchmark::Counter::kIsRate);
    state.SetComplexityN(static_cast<std::int64_t>(tree.num_leaves()));
}

/// Field wrapper that accumulates the time spent in distance queries (single thread).
struct TimedField {
    const SurfaceIndex* index;
    mutable double seconds = 0;
    mutable std::size_t calls = 0;
    double signed_distance(const Point& p) const {
        const auto t0 = std::chrono::steady_clock::now();
        const double d = index->signed_distance(p);
        seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        ++calls;
        return d;
    }
    double signed_distance(const Point& p, Eigen::Vector3d& g) const {
        const auto t0 = std::chrono::steady_clock::now();
        const double d = index->signed_distance(p, g);
        seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        ++calls;
        return d;
    }
};

template <class P>
void BM_DistanceShare(benchmark::State& state) {
    const SurfaceIndex* index = model("bunny.obj");
    if (!index) {
        state.SkipWithError("data not found");
        return;
    }
    const int level = static_cast<int>(state.range(0)) + level_offset<P>();
    double in_field = 0, total = 0;
    std::size_t calls = 0, leaves = 0;
    for (auto _ : state) {
        TimedField field{index};
        Tree<P> tree(policy_for<P>(index->bounding_box()), TreeOptions{.max_level = level, .threads = 1});
        const auto t0 = std::chrono::steady_clock::now();
        tree.refine(error_function(field, {.tolerance = 0.02}));
        total += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        in_field += field.seconds;
        calls += field.calls;
        leaves = tree.num_leaves();
    }
    state.counters["leaves"] = static_cast<double>(leaves);
    state.counters["distance_share"] = in_field / total;
    state.counters["queries"] = static_cast<double>(calls) / state.iterations();
    state.counters["us/query"] = 1e6 * in_field / std::max<std::size_t>(calls, 1);
}

template <class P>
void BM_RefineBalanceBunny(benchmark::State& state) {
    BM_RefineBalance<P>(state, "bunny.obj");
}
template <class P>
void BM_RefineBalanceArmadillo(benchmark::State& state) {
    BM_RefineBalance<P>(state, "armadillo.obj");
}

}  // namespace

BENCHMARK_TEMPLATE(BM_Balance, CubeCell)->DenseRange(7, 10)->Unit(benchmark::kMillisecond)->Complexity(benchmark::oN);
BENCHMARK_TEMPLATE(BM_Balance, RhombicCell)->DenseRange(7, 10)->Unit(benchmark::kMillisecond)->Complexity(benchmark::oN);
BENCHMARK_TEMPLATE(BM_IsBalanced, CubeCell)->DenseRange(7, 9)->Unit(benchmark::kMillisecond)->Complexity(benchmark::oN);
BENCHMARK_TEMPLATE(BM_IsBalanced, RhombicCell)->DenseRange(7, 9)->Unit(benchmark::kMillisecond)->Complexity(benchmark::oN);
BENCHMARK_TEMPLATE(BM_RefineBalanceBunny, CubeCell)->DenseRange(5, 8)->Unit(benchmark::kMillisecond)->Complexity(benchmark::oN);
BENCHMARK_TEMPLATE(BM_RefineBalanceBunny, RhombicCell)->DenseRange(5, 8)->Unit(benchmark::kMillisecond)->Complexity(benchmark::oN);
BENCHMARK_TEMPLATE(BM_RefineBalanceArmadillo, CubeCell)->DenseRange(5, 8)->Unit(benchmark::kMillisecond)->Complexity(benchmark::oN);
BENCHMARK_TEMPLATE(BM_RefineBalanceArmadillo, RhombicCell)->DenseRange(5, 8)->Unit(benchmark::kMillisecond)->Complexity(benchmark::oN);
BENCHMARK_TEMPLATE(BM_DistanceShare, CubeCell)->Arg(7)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_TEMPLATE(BM_DistanceShare, RhombicCell)->Arg(7)->Unit(benchmark::kMillisecond)->Iterations(1);
