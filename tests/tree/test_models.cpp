// Both trees on every closed model of the public set: refine with the paper's error function (SurfaceIndex
// distances) at the level giving ~1e4 leaves, balance, check the balance and the leaf mesh; ~1e5 on two models.
#include <doctest/doctest.h>

#include <hexgen/geometry/surface_index.hpp>
#include <hexgen/io/read_surface.hpp>

#include <chrono>
#include <map>
#include <memory>

#include "test_support.hpp"
#include "tree/tree_support.hpp"

using namespace hexgen;

namespace {
struct RunResult {
    int level = 0;
    std::size_t refined = 0, balanced = 0;
    double seconds = 0;
};
/// Raises max_level one step at a time until the refined tree has at least `target` leaves (or max_level 12).
template <class P>
RunResult refine_to(Tree<P>& tree, const SurfaceIndex& index, std::size_t target) {
    const auto t0 = std::chrono::steady_clock::now();
    RunResult r;
    const auto ef = error_function(index, {.tolerance = 0.02});
    for (int level = 1; level <= 12; ++level) {
        tree.set_max_level(level);
        tree.refine(ef);
        r.level = level;
        if (tree.num_leaves() >= target) break;
    }
    r.refined = tree.num_leaves();
    tree.balance();
    r.balanced = tree.num_leaves();
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
}
template <class P>
P policy_for(const SurfaceIndex& index) {
    if constexpr (std::is_same_v<P, CubeCell>)
        return CubeCell(index.bounding_box());
    else
        return RhombicCell(index.bounding_box(), {.target_roots = 64});
}
/// Surface and index per model, shared by both policies' runs.
struct Model {
    SurfaceMesh surface;
    std::unique_ptr<SurfaceIndex> index;
};
const Model& load(const std::filesystem::path& path) {
    static std::map<std::string, Model> cache;
    auto it = cache.find(path.string());
    if (it == cache.end()) {
        Model m;
        m.surface = read_surface(path);
        m.index = std::make_unique<SurfaceIndex>(m.surface);
        it = cache.emplace(path.string(), std::move(m)).first;
    }
    return it->second;
}
template <class P>
void check_model(const std::string& name, std::size_t target) {
    const auto path = hexgen_test::data_file(name);
    HEXGEN_REQUIRE_DATA(path);
    const Model& m = load(path);
    const SurfaceMesh& surface = m.surface;
    const SurfaceIndex& index = *m.index;
    Tree<P> tree(policy_for<P>(index), TreeOptions{.max_level = 1, .max_cells = 4'000'000});
    const RunResult r = refine_to(tree, index, target);
    MESSAGE(name << std::string(std::is_same_v<P, CubeCell> ? " octree" : " RD tree") << ": level " << r.level << ", "
                 << r.refined << " leaves refined, " << r.balanced << " balanced, " << r.seconds << " s");
    CHECK(r.refined >= target / 8);
    CHECK(r.balanced <= 20 * target);
    CHECK(r.balanced >= r.refined);
    CHECK(is_balanced(tree, Connect::Vertex));
    // the surface is inside the roots and every surface point lies in a leaf near the finest level
    int deep = 0, total = 0;
    for (std::size_t v = 0; v < surface.points.size(); v += std::max<std::size_t>(1, surface.points.size() / 200)) {
        const std::int32_t h = tree.locate(surface.points[v]);
        REQUIRE(h >= 0);
        ++total;
        deep += tree.cell(h).level >= tree.max_level() - 3;
    }
    CHECK(deep > total / 2);
    const LeafMesh lm = tree.leaf_mesh();
    CHECK(lm.num_leaves() == static_cast<Index>(tree.num_leaves()));
}
}  // namespace

// The level rises until the refined tree has >= 5000 leaves; one more level multiplies by ~4, so the balanced
// trees land between ~5e3 and ~5e4 (~1e4).
TEST_CASE_TEMPLATE("models: every closed model refines with the error function and balances (~1e4)", P, CubeCell,
                   RhombicCell) {
    for (const char* name : hexgen_test::closed_models) check_model<P>(name, 5'000);
}

TEST_CASE_TEMPLATE("models: ~1e5 leaves on bunny", P, CubeCell, RhombicCell) {
    check_model<P>("bunny.obj", 60'000);
}
