// choose_leaf_targets (tree/leaf_target.hpp): the level search of examples/tree_sweep at the 1e4 size on a few
// public models, both policies; a fresh refine + balance at the chosen level reproduces the searched count.
#include <doctest/doctest.h>

#include <hexgen/geometry/surface_index.hpp>
#include <hexgen/io/read_surface.hpp>
#include <hexgen/tree/leaf_target.hpp>

#include "test_support.hpp"
#include "tree/tree_support.hpp"

using namespace hexgen;

namespace {
template <class P>
P policy_for(const Box& box) {
    if constexpr (std::is_same_v<P, CubeCell>)
        return CubeCell(box);
    else
        return RhombicCell(box);
}

/// Signed distance to the plane z = 0.3 x + 0.1: linear, so the error function never asks for a split.
struct PlaneField {
    double signed_distance(const Point& p) const { return (p.z() - 0.3 * p.x() - 0.1) / std::sqrt(1.09); }
    double signed_distance(const Point& p, Eigen::Vector3d& g) const {
        g = Eigen::Vector3d(-0.3, 0, 1) / std::sqrt(1.09);
        return signed_distance(p);
    }
};
}  // namespace

TEST_CASE_TEMPLATE("leaf_target: ~1e4 balanced leaves on sphere, fandisk and bunny, reproduced by a fresh run", P,
                   CubeCell, RhombicCell) {
    for (const char* name : {"sphere.off", "fandisk.obj", "bunny.obj"}) {
        const auto path = hexgen_test::data_file(name);
        HEXGEN_REQUIRE_DATA(path);
        CAPTURE(std::string(name));
        const SurfaceIndex index(read_surface(path));
        const P policy = policy_for<P>(index.bounding_box());
        const double targets[] = {1e4};
        const TreeOptions options{.max_cells = 2'000'000, .threads = 2};
        const std::vector<LeafTargetChoice> choice = choose_leaf_targets(policy, index, targets, {}, options);
        REQUIRE(choice.size() == 1);
        const LeafTargetChoice& c = choice[0];
        MESSAGE(std::string(name) << ": tolerance " << c.tolerance << ", level " << c.level << ", " << c.leaves << " leaves");
        // one level multiplies the count by ~4 (surface) to ~8, so the nearest level is within a factor ~3
        CHECK(c.leaves >= 3'000);
        CHECK(c.leaves <= 30'000);
        CHECK(c.level >= 2);
        TreeOptions o = options;
        o.max_level = c.level;
        Tree<P> tree(policy, o);
        tree.refine(error_function(index, {.tolerance = c.tolerance}));
        tree.balance();
        CHECK(tree.num_leaves() == c.leaves);
        CHECK(is_balanced(tree, Connect::Vertex));
    }
}

TEST_CASE("leaf_target: a field the error function never refines saturates at every tolerance, and stops") {
    Box box;
    box.lo = Point::Constant(-1);
    box.hi = Point::Constant(1);
    const CubeCell policy(box);
    const PlaneField plane;
    const double targets[] = {1e3, 1e5};
    const auto choice = choose_leaf_targets(policy, plane, targets, {.tolerances = 3, .max_level = 8},
                                            TreeOptions{.threads = 1});
    REQUIRE(choice.size() == 2);
    // every tolerance saturates at the same small tree: the smallest tolerance is reported, with that tree's count
    CHECK(choice[1].tolerance == doctest::Approx(0.02 * 0.25 * 0.25));
    CHECK(choice[1].leaves == choice[0].leaves);
    CHECK(choice[1].leaves < 1000);
    const double bad[] = {0.0};
    CHECK_THROWS_AS(choose_leaf_targets(policy, plane, bad), Error);
    CHECK_THROWS_AS(choose_leaf_targets(policy, plane, targets, {.tolerances = 0}), Error);
}
