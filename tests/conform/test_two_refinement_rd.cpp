// TwoRefinement on the rhombic-dodecahedral tree (Tree<RhombicCell>): random refinements, one refined ball,
// a band around sphere.off, the pipeline's trees of small closed models at three depths (all closed models and
// 1000 random trees: manual runs); every output must be valid (validate_mesh ok, no inverted hex) and fill the
// leaves' volume exactly. Also: the node-link pillowability test and its smallest-split choice, and the quality
// before any later smoothing (min scaled Jacobian bounds as measured, with margin).
#include <doctest/doctest.h>

#include <hexgen/conform/two_refinement.hpp>
#include <hexgen/conform/validate.hpp>
#include <hexgen/geometry/surface_index.hpp>
#include <hexgen/io/read_surface.hpp>
#include <hexgen/pipeline/stages/tree_stage.hpp>
#include <hexgen/tree/criteria.hpp>
#include <hexgen/tree/rhombic_cell.hpp>
#include <hexgen/tree/tree.hpp>

#include <filesystem>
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

/// The RD tree the default pipeline builds for a surface at finest level `level` (every cell to min_level, the
/// finest band with a margin of 3 finest edges), vertex balanced.
Tree<RhombicCell> pipeline_rd_tree(const SurfaceIndex& index, int level, int min_level) {
    MeshOptions o;
    o.max_level = level;
    int l = 0;
    RhombicCell policy = detail::make_policy<RhombicCell>(index.bounding_box(), o, index.diagonal(), l);
    Tree<RhombicCell> tree(std::move(policy), TreeOptions{.max_level = l, .threads = 2});
    const auto view = tree.view(tree.leaves().front());
    const double finest = view.size / std::ldexp(1.0, l - view.level);
    const SurfaceBand<SurfaceIndex> band{&index, l, 3.0 * finest};
    tree.refine(any_of(MinLevel{std::min(min_level, l)}, band));
    tree.balance(Connect::Vertex);
    return tree;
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
    CHECK(r.rep.min_scaled_jacobian > 0.05);  // measured 0.13 (was 0.004 before the node optimisation)
    CHECK(r.rep.propagated_splits() < 1100);   // measured 991 (1191 when every cell of a failing component was split)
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
    CHECK(worst > 0.02);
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
    CHECK(r.rep.leaves < 45000);  // measured 38,640 (93,464 when every cell of a failing component was split)
    CHECK(r.rep.min_scaled_jacobian > 0.05);
}

TEST_CASE("two_refinement rd: node link components, pillowability and the smallest split") {
    // a node of the octree lattice seen as an RD-style link: 8 axis octants around v, edge keys +-1
    auto octant_link = [](unsigned coarse_bits, std::vector<std::uint8_t>& coarse) {
        detail::NodeLink L;
        for (int o = 0; o < 8; ++o) {
            const GridKey ex{(o & 1) ? -1 : 1, 0, 0}, ey{0, (o & 2) ? -1 : 1, 0}, ez{0, 0, (o & 4) ? -1 : 1};
            detail::LinkTri t{static_cast<Index>(o), 0, {}};
            const GridKey e[3] = {ex, ey, ez};
            for (int k = 0; k < 3; ++k) {
                int id = -1;
                for (std::size_t i = 0; i < L.lverts.size(); ++i)
                    if (L.lverts[i] == e[k]) id = static_cast<int>(i);
                if (id < 0) {
                    id = static_cast<int>(L.lverts.size());
                    L.lverts.push_back(e[k]);
                }
                t.lv[k] = id;
            }
            L.tris.push_back(t);
            coarse.push_back((coarse_bits >> o) & 1);
        }
        L.connect();
        return L;
    };
    for (int t = 0; t < 8; ++t) {
        int n = 0;
        std::vector<std::uint8_t> c;
        const detail::NodeLink L = octant_link(0xFFu, c);
        for (int e = 0; e < 3; ++e) n += L.adj[t][e] >= 0;
        CHECK(n == 3);  // every octant has three face neighbours around v
    }
    {  // octants 0..3 coarse, 4..7 fine: one disk component pillowed along the normal into the coarse side
        std::vector<std::uint8_t> c;
        const detail::NodeLink L = octant_link(0x0Fu, c);
        const auto comps = detail::link_components(L, c);
        REQUIRE(comps.size() == 1);
        CHECK(comps[0].why == 0);
        CHECK(comps[0].dir.dot(Vec3(0, 0, 1)) > 0.999);
    }
    {  // two coarse octants touching along an edge only (0 and 3): two components
        std::vector<std::uint8_t> c;
        const detail::NodeLink L = octant_link((1u << 0) | (1u << 3), c);
        CHECK(detail::link_components(L, c).size() == 2);
    }
    {  // the twisted "screw" of the octree note (octants 000, 100, 110, 001 coarse): one disk component whose
       // transition faces hold +n and -n of one axis, so no straight pillow edge exists
        std::vector<std::uint8_t> c;
        const detail::NodeLink L = octant_link((1u << 0) | (1u << 1) | (1u << 3) | (1u << 4), c);
        const auto comps = detail::link_components(L, c);
        REQUIRE(comps.size() == 1);
        CHECK(comps[0].why == 4);
    }
}

namespace {
struct ModelRun {
    bool valid = false;
    long inverted = 0;
    double volume_error = 1, min_sj = 0;
    std::int64_t hexes = 0, leaves_before = 0, leaves_after = 0;
};
ModelRun conform_model(const std::filesystem::path& path, int level, int min_level) {
    const SurfaceMesh surface = read_surface(path);
    const SurfaceIndex index(surface);
    Tree<RhombicCell> tree = pipeline_rd_tree(index, level, min_level);
    ModelRun m;
    m.leaves_before = static_cast<std::int64_t>(tree.num_leaves());
    const RdRun r = conform_and_check(tree, 2);
    m.valid = r.valid;
    m.inverted = r.inverted;
    m.volume_error = r.volume_error;
    m.min_sj = r.rep.min_scaled_jacobian;
    m.hexes = r.rep.hexes_out;
    m.leaves_after = r.rep.leaves;
    return m;
}
}  // namespace

TEST_CASE("two_refinement rd: pipeline trees of small closed models at three depths") {
    // small graded trees: the band at level 1, 2, 3 above level-0 cells (up to three interfaces)
    for (const std::string name : {"tetrahedron.off", "joint.off"}) {
        const auto path = hexgen_test::data_file(name);
        HEXGEN_REQUIRE_DATA(path);
        const int top = name == "joint.off" ? 2 : 3;  // joint at level 3: 235k hexes, too slow for CI (manual test)
        for (int level = 1; level <= top; ++level) {
            const ModelRun m = conform_model(path, level, 0);
            INFO(name << " level " << level);
            MESSAGE(name << " level " << level << ": leaves " << m.leaves_before << " -> " << m.leaves_after << ", hexes " << m.hexes
                         << ", min SJ " << m.min_sj);
            CHECK(m.valid);
            CHECK(m.inverted == 0);
            CHECK(m.volume_error < 1e-12);
            CHECK(m.min_sj > 0.02);
        }
    }
}

TEST_CASE("two_refinement rd: every closed model at three depths (manual run: --no-skip -tc='*every closed*')" * doctest::skip()) {
    const char* closed[] = {"bunny.obj", "igea.ply", "decimated-max.obj", "armadillo.obj", "spot.obj", "fertility.off",
                            "fandisk.obj", "joint.off", "anchor_dense.off", "hook.stl", "lever.stl", "part.off",
                            "pinion.off", "cheese.off", "sphere.off", "ellipsoid.off", "cube.off", "tetrahedron.off"};
    for (const std::string name : closed) {
        const auto path = hexgen_test::data_file(name);
        HEXGEN_REQUIRE_DATA(path);
        for (int level = 2; level <= 4; ++level) {  // the pipeline's min level (2) below a band at level 2, 3, 4
            const ModelRun m = conform_model(path, level, std::min(2, level - 1));
            INFO(name << " level " << level);
            MESSAGE(name << " level " << level << ": leaves " << m.leaves_before << " -> " << m.leaves_after << ", hexes " << m.hexes
                         << ", min SJ " << m.min_sj);
            CHECK(m.valid);
            CHECK(m.inverted == 0);
            CHECK(m.volume_error < 1e-12);
        }
    }
}

TEST_CASE("two_refinement rd: 1000 random RD trees (manual run: --no-skip -tc='*1000 random RD*')" * doctest::skip()) {
    int ok = 0;
    double worst = 1;
    long propagated = 0, leaves = 0;
    for (unsigned seed = 1000; seed < 2000; ++seed) {
        std::mt19937 rng(seed);
        Tree<RhombicCell> tree(RhombicCell(unit_box(1, 0.6 + 0.05 * (seed % 7), 0.4 + 0.05 * (seed % 5)), {.target_roots = 8 + int(seed % 5) * 6}),
                               TreeOptions{.max_level = 4});
        tree.refine_uniform(1);
        const unsigned p = 5 + seed % 11;
        for (int round = 0; round < 3; ++round) {
            std::vector<std::int32_t> pick;
            for (std::int32_t l = 0; l < static_cast<std::int32_t>(tree.num_leaves()); ++l)
                if (rng() % p == 0 && tree.cell(l).level < 3) pick.push_back(l);
            tree.split_leaves(pick);
        }
        tree.balance();
        const RdRun r = conform_and_check(tree);
        const bool good = r.valid && r.inverted == 0 && r.volume_error < 1e-12;
        if (good) ++ok;
        else MESSAGE("seed " << seed << " failed");
        worst = std::min(worst, r.rep.min_scaled_jacobian);
        propagated += r.rep.propagated_splits();
        leaves += r.rep.leaves;
    }
    MESSAGE("1000 random RD trees: valid " << ok << ", worst min SJ " << worst << ", propagated splits " << propagated << " over "
                                           << leaves << " final leaves");
    CHECK(ok == 1000);
}
