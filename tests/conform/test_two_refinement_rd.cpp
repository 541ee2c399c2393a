// TwoRefinement on the rhombic-dodecahedral tree (Tree<RhombicCell>): random refinements, one refined ball,
// and a band around sphere.off; every output must be valid (validate_mesh ok, no inverted hex) and fill the
// leaves' volume exactly.
#include <doctest/doctest.h>

#include <hexgen/conform/two_refinement.hpp>
#include <hexgen/conform/validate.hpp>
#include <hexgen/geometry/surface_index.hpp>
#include <hexgen/io/read_surface.hpp>
#include <hexgen/tree/criteria.hpp>
#include <hexgen/tree/rhombic_cell.hpp>
#include <hexgen/tree/tree.hpp>

#include <random>

#include "conform/mesh_check.hpp"
#include "test_support.hpp"

using namespace hexgen;

namespace {

double leaves_volume(const LeafMesh& lm) {
    double v = 0;
    for (Index c = 0; c < lm.num_leaves(); ++c) {
        std::array<Point, 8> p;
        for (int j = 0; j < 8; ++j) p[j] = lm.points[lm.hexes[c][j]];
        v += hexgen_test::hex_volume(p);
    }
    return v;
}

struct RdRun {
    ConformReport rep;
    bool valid = false;
    double min_sj = 1, volume_error = 1;
    long inverted = 0;
};

RdRun conform_and_check(Tree<RhombicCell>& tree, int threads = 1) {
    RdRun r;
    const ConformResult res = conform_two_refinement(tree, ConformOptions{.threads = threads});
    r.rep = res.report;
    const LeafMesh lm = tree.leaf_mesh();  // the final tree
    const MeshValidity v = validate_mesh(res.mesh, ValidateOptions{.threads = 1});
    r.valid = v.ok();
    if (!r.valid) MESSAGE(to_text(v));
    double vol = 0;
    for (Index h = 0; h < res.mesh.num_hexes(); ++h) {
        const double q = scaled_jacobian(res.mesh.corners(h));
        r.min_sj = std::min(r.min_sj, q);
        r.inverted += !(q > 0);
        vol += hexgen_test::hex_volume(res.mesh.corners(h));
    }
    const double want = leaves_volume(lm);
    r.volume_error = std::abs(vol - want) / want;
    return r;
}

Box unit_box(double x = 1, double y = 0.8, double z = 0.6) {
    Box b;
    b.extend(Point(0, 0, 0));
    b.extend(Point(x, y, z));
    return b;
}

}  // namespace

TEST_CASE("two_refinement rd: uniform RD tree needs no template and stays valid") {
    Tree<RhombicCell> tree(RhombicCell(unit_box(), {.target_roots = 30}), TreeOptions{.max_level = 3});
    tree.refine_uniform(1);
    const RdRun r = conform_and_check(tree);
    CHECK(r.valid);
    CHECK(r.inverted == 0);
    CHECK(r.rep.template_hexes == 0);
    CHECK(r.volume_error < 1e-12);
}

TEST_CASE("two_refinement rd: one refined ball") {
    Tree<RhombicCell> tree(RhombicCell(unit_box(), {.target_roots = 40}), TreeOptions{.max_level = 4});
    tree.refine_uniform(1);
    tree.refine(InSphere{Point(0.5, 0.4, 0.3), 0.2, 3});
    const std::size_t before = tree.num_leaves();
    const RdRun r = conform_and_check(tree);
    MESSAGE("RD ball: leaves " << before << " -> " << r.rep.leaves << ", extra splits " << r.rep.propagated_splits()
                               << ", hexes " << r.rep.hexes_out << ", template hexes " << r.rep.template_hexes << ", min SJ "
                               << r.rep.min_scaled_jacobian << ", mean SJ " << r.rep.mean_scaled_jacobian << ", "
                               << r.rep.time_total_s << " s");
    CHECK(r.valid);
    CHECK(r.inverted == 0);
    CHECK(r.rep.inverted_hexes == 0);
    CHECK(r.rep.template_hexes > 0);
    CHECK(r.rep.hexes_out == static_cast<std::int64_t>(r.rep.leaves) + r.rep.template_hexes);
    CHECK(r.volume_error < 1e-12);
    CHECK(r.rep.min_scaled_jacobian > 0);
}

TEST_CASE("two_refinement rd: random RD trees (fixed seeds)") {
    double worst = 1;
    int runs = 0;
    for (unsigned seed = 1; seed <= 24; ++seed) {
        std::mt19937 rng(seed);
        Tree<RhombicCell> tree(RhombicCell(unit_box(1, 0.7 + 0.02 * (seed % 5), 0.5), {.target_roots = 12 + int(seed % 4) * 6}),
                               TreeOptions{.max_level = 4});
        tree.refine_uniform(1);
        for (int round = 0; round < 2; ++round) {
            std::vector<std::int32_t> pick;
            for (std::int32_t l = 0; l < static_cast<std::int32_t>(tree.num_leaves()); ++l)
                if (rng() % 9 == 0 && tree.cell(l).level < 3) pick.push_back(l);
            tree.split_leaves(pick);
        }
        tree.balance();
        const RdRun r = conform_and_check(tree);
        INFO("seed " << seed);
        CHECK(r.valid);
        CHECK(r.inverted == 0);
        CHECK(r.volume_error < 1e-12);
        worst = std::min(worst, r.rep.min_scaled_jacobian);
        ++runs;
    }
    MESSAGE(runs << " random RD trees: worst min SJ " << worst);
    CHECK(worst > 0);
}

TEST_CASE("two_refinement rd: band around sphere.off") {
    const auto path = hexgen_test::data_file("sphere.off");
    HEXGEN_REQUIRE_DATA(path);
    const SurfaceMesh surface = read_surface(path);
    const SurfaceIndex index(surface);
    Tree<RhombicCell> tree(RhombicCell(index.bounding_box(), {.target_roots = 64}), TreeOptions{.max_level = 3});
    tree.refine_uniform(1);
    tree.refine(near_surface(index, 3));
    tree.balance();
    const std::size_t before = tree.num_leaves();
    const RdRun r = conform_and_check(tree, 2);
    MESSAGE("RD sphere band: leaves " << before << " -> " << r.rep.leaves << ", extra splits " << r.rep.propagated_splits()
                                      << ", hexes " << r.rep.hexes_out << ", min SJ " << r.rep.min_scaled_jacobian << ", mean SJ "
                                      << r.rep.mean_scaled_jacobian << ", " << r.rep.time_total_s << " s");
    CHECK(r.valid);
    CHECK(r.inverted == 0);
    CHECK(r.volume_error < 1e-12);
    CHECK(r.rep.template_hexes > 0);
}
