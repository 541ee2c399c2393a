// The conform stage on the library's own Tree<CubeCell>: random refinements of multi-root forests and a
// surface-driven tree of a public model.
#include <doctest/doctest.h>

#include <random>

#include <hexgen/conform/two_refinement.hpp>
#include <hexgen/conform/validate.hpp>
#include <hexgen/geometry/surface_index.hpp>
#include <hexgen/io/read_surface.hpp>
#include <hexgen/tree/criteria.hpp>
#include <hexgen/tree/cube_cell.hpp>
#include <hexgen/tree/tree.hpp>

#include "mesh_check.hpp"
#include "test_support.hpp"

using namespace hexgen;

namespace {
hexgen_test::MeshCheck check_filled_box(const HexMesh& m) {
    const Box b = m.bounding_box();
    return hexgen_test::check_box_mesh(m, b.lo, b.hi);
}
}  // namespace

TEST_CASE("Tree<CubeCell>: random refinements of multi-root forests") {
    double worst = 1;
    for (std::uint32_t seed = 1; seed <= 6; ++seed) {
        Box box;
        box.extend(Point(0, 0, 0));
        box.extend(Point(1.0 + 0.3 * seed, 1.0, 0.6 + 0.1 * seed));
        CubeCellOptions co;
        co.max_roots = 1 + static_cast<int>(seed % 3) * 6;
        Tree<CubeCell> tree(CubeCell(box, co), TreeOptions{.max_level = 5});
        tree.refine_uniform(seed % 2 ? 1 : 2);
        std::mt19937 rng(seed);
        for (int round = 0; round < 2; ++round) {
            const LeafMesh lm = tree.leaf_mesh();
            std::vector<std::int32_t> pick;
            for (Index c = 0; c < lm.num_leaves(); ++c)
                if (lm.level[c] < 4 && rng() % 9 == 0) pick.push_back(lm.leaf[c]);
            tree.split_leaves(pick);
        }
        ConformOptions opt;
        opt.threads = 2;
        ConformResult r = conform_two_refinement(tree, opt);
        CHECK(is_balanced(tree, Connect::Vertex));
        const auto c = check_filled_box(r.mesh);
        CHECK_MESSAGE(c.ok, "seed " << seed << ": " << c.problem);
        const MeshValidity v = validate_mesh(r.mesh);
        CHECK(v.ok());
        CHECK(r.report.inverted_hexes == 0);
        worst = std::min(worst, r.report.min_scaled_jacobian);
    }
    MESSAGE("Tree<CubeCell> random forests: worst min SJ " << worst);
    CHECK(worst > 0.1);
}

TEST_CASE("Tree<CubeCell>: surface band of sphere.off, and refine-once of a region") {
    const auto path = hexgen_test::data_file("sphere.off");
    HEXGEN_REQUIRE_DATA(path);
    const SurfaceMesh s = read_surface(path);
    const SurfaceIndex index(s);
    Tree<CubeCell> tree(CubeCell(s.bounding_box()), TreeOptions{.max_level = 5});
    tree.refine_uniform(2);
    tree.refine(near_surface(index, 4));
    ConformResult r = conform_two_refinement(tree, ConformOptions{.threads = 2});
    const auto c = check_filled_box(r.mesh);
    CHECK_MESSAGE(c.ok, c.problem);
    CHECK(validate_mesh(r.mesh).ok());
    MESSAGE("sphere band: leaves " << r.report.leaves << ", hexes " << r.report.hexes_out << ", propagated "
                                   << r.report.propagated_splits() << ", min SJ " << r.report.min_scaled_jacobian);
    CHECK(r.report.min_scaled_jacobian > 0.1);

    // refine once the leaves whose centre lies in a small ball (the Fig. 6 style request)
    const LeafMesh lm = tree.leaf_mesh();
    const Point centre = s.bounding_box().center() + Point(0.3, 0.2, 0.1) * s.bounding_box().diagonal() * 0.3;
    std::vector<std::int32_t> pick;
    for (Index i = 0; i < lm.num_leaves(); ++i) {
        Point m = Point::Zero();
        for (Index v : lm.hexes[i]) m += lm.points[v] / 8.0;
        if ((m - centre).norm() < 0.15 * s.bounding_box().diagonal()) pick.push_back(lm.leaf[i]);
    }
    REQUIRE(!pick.empty());
    ConformResult q = conform_two_refinement(tree, std::span<const std::int32_t>(pick), ConformOptions{.threads = 2});
    CHECK(q.report.requested_splits == static_cast<std::int64_t>(pick.size()));
    const auto c2 = check_filled_box(q.mesh);
    CHECK_MESSAGE(c2.ok, c2.problem);
    CHECK(q.report.inverted_hexes == 0);
}
