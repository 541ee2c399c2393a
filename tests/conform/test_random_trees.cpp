// Random balanced trees (fixed seeds), several roots (odd root grids too), up to 4 levels: the conform
// output must be valid by both the local exact check and conform/validate.hpp.
#include <doctest/doctest.h>

#include <random>

#include <hexgen/conform/two_refinement.hpp>
#include <hexgen/conform/validate.hpp>

#include "grid_forest.hpp"
#include "mesh_check.hpp"
#include "test_support.hpp"

using namespace hexgen;
using hexgen_test::GridForest;

namespace {

/// Random refinement: `rounds` rounds, each splitting every leaf below max level with probability p.
GridForest random_forest(std::uint32_t seed, int nx, int ny, int nz, int max_level, int rounds, double p) {
    GridForest g(nx, ny, nz, max_level);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> U(0, 1);
    for (int r = 0; r < rounds; ++r) {
        std::vector<std::int32_t> pick;
        for (std::size_t i = 0; i < g.cells.size(); ++i)
            if (g.cells[i].leaf && g.cells[i].level < max_level && U(rng) < p) pick.push_back(static_cast<std::int32_t>(i));
        g.split_leaves(pick);
    }
    return g;
}

}  // namespace

TEST_CASE("random multi-level trees: valid, conforming, positive, exact volume") {
    int runs = 0, ok = 0;
    double worst = 1;
    long propagated = 0, fixes = 0;
    for (std::uint32_t seed = 1; seed <= 40; ++seed) {
        const int nx = 1 + seed % 3, ny = 1 + (seed / 3) % 2, nz = 1 + (seed / 7) % 2;
        GridForest g = random_forest(seed, nx, ny, nz, 4, 3, seed % 2 ? 0.25 : 0.12);
        ConformOptions opt;
        opt.threads = 2;
        ConformResult r = conform_two_refinement(g, opt);
        const auto e = g.extent();
        const auto c = hexgen_test::check_box_mesh(r.mesh, Point::Zero(), Point(e[0], e[1], e[2]));
        ++runs;
        if (c.ok) ++ok;
        else MESSAGE("seed " << seed << ": " << c.problem);
        CHECK(g.is_balanced());
        CHECK(r.report.inverted_hexes == 0);
        CHECK(r.report.hexes_out == r.mesh.num_hexes());
        CHECK(r.report.hexes_out == r.report.leaves + r.report.template_hexes);
        CHECK(r.mesh.cell_attributes.at("level").size() == r.mesh.hexes.size());
        if (seed % 8 == 1) {
            const MeshValidity v = validate_mesh(r.mesh);
            CHECK(v.ok());
            CHECK(v.volumes_match());
            CHECK(v.components.size() == 1);
        }
        worst = std::min(worst, c.min_sj);
        propagated += r.report.propagated_splits();
        fixes += r.report.non_manifold_splits;
    }
    CHECK(ok == runs);
    MESSAGE(runs << " random trees: worst min SJ " << worst << ", propagated splits " << propagated
                 << " (non-manifold " << fixes << ")");
    CHECK(worst >= 0.2);  // before any smoothing
}

TEST_CASE("refine-once entry point and report") {
    GridForest g(2, 2, 2, 3);
    g.refine_all_to(1);
    // one leaf at the domain corner: the octree sibling rule would refine its 7 siblings; the block grid
    // shifted by one cell puts it alone in a block cut by the domain boundary at the block's centre planes
    // (valid: the template's mirror planes lie on the boundary), so no pairing split is needed
    const auto leaves = g.leaves_in({0, 0, 0}, {4, 4, 4});
    REQUIRE(leaves.size() == 1);
    ConformResult r = conform_two_refinement(g, std::span<const std::int32_t>(leaves));
    CHECK(r.report.requested_splits == 1);
    CHECK(r.report.pairing_splits == 0);
    CHECK(r.report.policy == "two_refinement");
    CHECK(r.report.transition_faces > 0);
    CHECK(r.report.pillow_nodes > 0);
    CHECK(r.report.min_scaled_jacobian > 0.1);
    const auto e = g.extent();
    const auto c = hexgen_test::check_box_mesh(r.mesh, Point::Zero(), Point(e[0], e[1], e[2]));
    CHECK_MESSAGE(c.ok, c.problem);
    CHECK(r.mesh.boundary.size() > 0);
    // the stage's one-pass boundary equals the hashing compute_boundary
    HexMesh copy = r.mesh;
    compute_boundary(copy);
    REQUIRE(copy.boundary.size() == r.mesh.boundary.size());
    for (std::size_t i = 0; i < copy.boundary.size(); ++i) {
        CHECK(copy.boundary[i].nodes == r.mesh.boundary[i].nodes);
        CHECK(copy.boundary[i].hex == r.mesh.boundary[i].hex);
    }
}

TEST_CASE("unbalanced or unpaired input is repaired, a uniform tree passes through unchanged") {
    GridForest u(3, 1, 2, 2);
    u.refine_all_to(2);
    ConformResult r = conform_two_refinement(u);
    CHECK(r.mesh.num_hexes() == 6 * 64);
    CHECK(r.report.propagated_splits() == 0);
    CHECK(r.report.transition_faces == 0);
    CHECK(r.report.min_scaled_jacobian == doctest::Approx(1.0));

    GridForest g(1, 1, 1, 5);
    g.refine_point_to({13, 7, 21}, 5);  // one cell down to level 5: needs balance and pairing
    CHECK(!g.is_balanced());
    ConformResult s = conform_two_refinement(g);
    CHECK(s.report.balance_splits > 0);
    CHECK(g.is_balanced());
    const auto c = hexgen_test::check_box_mesh(s.mesh, Point::Zero(), Point(1, 1, 1));
    CHECK_MESSAGE(c.ok, c.problem);
}

TEST_CASE("1000 random trees (manual run: --no-skip -tc='1000*')" * doctest::skip()) {
    int ok = 0;
    double worst = 1, mean = 0;
    long propagated = 0, leaves = 0;
    for (std::uint32_t seed = 1000; seed < 2000; ++seed) {
        const int nx = 1 + seed % 3, ny = 1 + (seed / 3) % 2, nz = 1 + (seed / 7) % 2;
        GridForest g = random_forest(seed, nx, ny, nz, 4, 3, 0.05 + 0.25 * ((seed * 7919) % 100) / 100.0);
        ConformResult r = conform_two_refinement(g, ConformOptions{.threads = 2});
        // the per-region offsets on the same trees
        GridForest h = random_forest(seed, nx, ny, nz, 4, 3, 0.05 + 0.25 * ((seed * 7919) % 100) / 100.0);
        const ConformResult rr = conform_two_refinement(h, ConformOptions{.threads = 2, .region_offsets = true});
        const auto er = h.extent();
        const auto cr = hexgen_test::check_box_mesh(rr.mesh, Point::Zero(), Point(er[0], er[1], er[2]));
        CHECK_MESSAGE(cr.ok, "seed " << seed << " (region offsets): " << cr.problem);
        CHECK(cr.min_sj >= 0.2);
        const auto e = g.extent();
        const auto c = hexgen_test::check_box_mesh(r.mesh, Point::Zero(), Point(e[0], e[1], e[2]));
        if (c.ok) ++ok;
        else MESSAGE("seed " << seed << ": " << c.problem);
        worst = std::min(worst, c.min_sj);
        mean += c.mean_sj;
        propagated += r.report.propagated_splits();
        leaves += r.report.leaves;
    }
    CHECK(ok == 1000);
    CHECK(worst >= 0.2);
    MESSAGE("1000 random trees: valid " << ok << ", worst min SJ " << worst << ", mean of mean SJ " << mean / 1000
                                        << ", propagated splits " << propagated << " over " << leaves << " final leaves");
}

namespace {
/// Scattered deep refinement (like the thin-part cells of a surface tree): `points` random key cells
/// refined to the finest level of a uniform level-2 forest. Such trees made the old round-by-round
/// pairing / pillowability loop cascade through dozens of rounds (bunny --thin-levels 2: > 100 rounds).
GridForest scattered_forest(std::uint32_t seed, int points, int max_level) {
    GridForest g(2, 2, 1 + seed % 2, max_level);
    g.refine_all_to(2);
    std::mt19937 rng(seed);
    const auto e = g.extent();
    const std::int64_t R = g.size(0);
    for (int i = 0; i < points; ++i) {
        GridKey k{};
        for (int a = 0; a < 3; ++a) k[a] = static_cast<std::int64_t>(rng() % static_cast<std::uint32_t>(e[a] * R));
        g.refine_point_to(k, max_level);
    }
    return g;
}
}  // namespace

TEST_CASE("scattered deep refinement: one closure pass, valid, terminates (regression: 100-round failure)") {
    double worst = 1;
    long propagated = 0;
    for (std::uint32_t seed = 1; seed <= 12; ++seed) {
        GridForest g = scattered_forest(seed, 6 + static_cast<int>(seed % 5) * 4, 5);
        g.balance();
        ConformOptions opt;
        opt.threads = 2;
        opt.max_iterations = 3;  // the closure reaches its fixed point in one pass (+ the final check)
        ConformResult r = conform_two_refinement(g, opt);
        CHECK(r.report.iterations <= 1);
        CHECK(g.is_balanced());
        const auto e = g.extent();
        const auto c = hexgen_test::check_box_mesh(r.mesh, Point::Zero(), Point(e[0], e[1], e[2]));
        CHECK_MESSAGE(c.ok, "seed " << seed << ": " << c.problem);
        CHECK(r.report.inverted_hexes == 0);
        CHECK(c.volume == doctest::Approx(e[0] * e[1] * e[2]).epsilon(1e-12));
        worst = std::min(worst, c.min_sj);
        propagated += r.report.propagated_splits();
    }
    MESSAGE("scattered trees: worst min SJ " << worst << ", propagated splits " << propagated);
    CHECK(worst > 0.1);
}

TEST_CASE("block offsets: a 2x2x2 request off the octree sibling grid needs no pairing splits") {
    // level-2 cells of size 2 keys, 8 per axis; the request is cells 1..2 on every axis (odd offset)
    GridForest g(2, 2, 2, 3);
    g.refine_all_to(2);
    g.refine_box_to({2, 2, 2}, {6, 6, 6}, 3);
    ConformResult r = conform_two_refinement(g);
    CHECK(r.report.propagated_splits() == 0);
    CHECK(r.report.transition_faces == 24);
    auto c = hexgen_test::check_box_mesh(r.mesh, Point::Zero(), Point(2, 2, 2));
    CHECK_MESSAGE(c.ok, c.problem);
    CHECK(c.min_sj > 0.1);
    // the same against the domain boundary: the last column (x cell 7) is half a shifted block
    GridForest b(2, 2, 2, 3);
    b.refine_all_to(2);
    b.refine_box_to({14, 2, 2}, {16, 6, 6}, 3);
    ConformResult s = conform_two_refinement(b);
    CHECK(s.report.propagated_splits() == 0);
    c = hexgen_test::check_box_mesh(s.mesh, Point::Zero(), Point(2, 2, 2));
    CHECK_MESSAGE(c.ok, c.problem);
    CHECK(c.min_sj > 0.1);
    // and on the octree grid nothing changes: siblings (offset 0) need no splits either
    GridForest a(2, 2, 2, 3);
    a.refine_all_to(2);
    a.refine_box_to({0, 4, 4}, {4, 8, 8}, 3);
    ConformResult t = conform_two_refinement(a);
    CHECK(t.report.propagated_splits() == 0);
    c = hexgen_test::check_box_mesh(t.mesh, Point::Zero(), Point(2, 2, 2));
    CHECK_MESSAGE(c.ok, c.problem);
}

TEST_CASE("block offsets per region: two separate requests on different block grids need no pairing splits") {
    // level-2 cells of size 2 keys, 8 per axis. Request A: cells 1..2 on every axis (odd offset); request B:
    // cells 6..7 on every axis (the octree siblings, offset 0); their level-1 parents do not touch.
    auto make = [] {
        GridForest g(2, 2, 2, 3);
        g.refine_all_to(2);
        g.refine_box_to({2, 2, 2}, {6, 6, 6}, 3);
        g.refine_box_to({12, 12, 12}, {16, 16, 16}, 3);
        return g;
    };
    GridForest a = make();
    ConformOptions opt;
    opt.region_offsets = true;
    ConformResult r = conform_two_refinement(a, opt);
    CHECK(r.report.propagated_splits() == 0);
    CHECK(r.report.transition_faces == 24 + 12);  // B lies in the domain corner: 3 of its macro faces are inside
    auto c = hexgen_test::check_box_mesh(r.mesh, Point::Zero(), Point(2, 2, 2));
    CHECK_MESSAGE(c.ok, c.problem);
    CHECK(c.min_sj > 0.1);
    CHECK(c.volume == doctest::Approx(8.0).epsilon(1e-12));
    // one offset per level (and no trials) cannot fit both: the check has teeth
    GridForest b = make();
    opt.region_offsets = false;
    opt.offset_trial_budget = 0;
    ConformResult s = conform_two_refinement(b, opt);
    CHECK(s.report.propagated_splits() > 0);
    c = hexgen_test::check_box_mesh(s.mesh, Point::Zero(), Point(2, 2, 2));
    CHECK_MESSAGE(c.ok, c.problem);
}

TEST_CASE("block offsets by trial: never more splits than the closure's own choice, output valid") {
    long trial_total = 0, plain_total = 0;
    for (std::uint32_t seed = 1; seed <= 30; ++seed) {
        GridForest base = random_forest(seed, 2, 2, 1 + seed % 2, 4, 3, 0.3);
        base.balance();
        GridForest g1 = base, g2 = base;
        ConformOptions with, without;
        without.offset_trial_budget = 0;
        const ConformResult r1 = conform_two_refinement(g1, with);
        const ConformResult r2 = conform_two_refinement(g2, without);
        CHECK(r1.report.propagated_splits() <= r2.report.propagated_splits());
        trial_total += r1.report.propagated_splits();
        plain_total += r2.report.propagated_splits();
        const auto e = g1.extent();
        const auto c = hexgen_test::check_box_mesh(r1.mesh, Point::Zero(), Point(e[0], e[1], e[2]));
        CHECK_MESSAGE(c.ok, "seed " << seed << ": " << c.problem);
        CHECK(c.volume == doctest::Approx(e[0] * e[1] * e[2]).epsilon(1e-12));
    }
    MESSAGE("propagated splits: by trial " << trial_total << ", closure's estimate " << plain_total);
}

TEST_CASE("fix lookahead: fewer splits in all than the block-cost estimate alone, output valid") {
    long look_total = 0, plain_total = 0;
    int changed = 0;
    for (std::uint32_t seed = 1; seed <= 30; ++seed) {
        GridForest base = random_forest(seed, 2, 2, 1 + seed % 2, 4, 3, 0.3);
        base.balance();
        GridForest g1 = base, g2 = base;
        ConformOptions with, without;
        with.offset_trial_budget = without.offset_trial_budget = 0;  // the lookahead alone
        without.fix_lookahead_budget = 0;
        const ConformResult r1 = conform_two_refinement(g1, with);
        const ConformResult r2 = conform_two_refinement(g2, without);
        look_total += r1.report.propagated_splits();
        plain_total += r2.report.propagated_splits();
        changed += r1.report.propagated_splits() != r2.report.propagated_splits();
        const auto e = g1.extent();
        const auto c = hexgen_test::check_box_mesh(r1.mesh, Point::Zero(), Point(e[0], e[1], e[2]));
        CHECK_MESSAGE(c.ok, "seed " << seed << ": " << c.problem);
        CHECK(c.min_sj >= 0.2);
        CHECK(c.volume == doctest::Approx(e[0] * e[1] * e[2]).epsilon(1e-12));
    }
    CHECK(look_total < plain_total);  // the option does something, and what it does is fewer splits
    CHECK(changed > 0);
    MESSAGE("propagated splits: with the lookahead " << look_total << ", estimate alone " << plain_total << " (" << changed
                                                     << " of 30 trees differ)");
}

TEST_CASE("fix lookahead: the same tree on 1 and 2 threads gives the same splits") {
    GridForest base = random_forest(7, 2, 2, 2, 4, 3, 0.3);
    base.balance();
    GridForest g1 = base, g2 = base;
    ConformOptions o1, o2;
    o1.threads = 1;
    o2.threads = 2;
    const ConformResult r1 = conform_two_refinement(g1, o1);
    const ConformResult r2 = conform_two_refinement(g2, o2);
    CHECK(r1.report.propagated_splits() == r2.report.propagated_splits());
    CHECK(r1.mesh.num_hexes() == r2.mesh.num_hexes());
    CHECK(r1.mesh.points == r2.mesh.points);
}

TEST_CASE("fix lookahead: the bounded trials (iterative deepening) choose as running every trial to its end") {
    std::int64_t fixes = 0, changed = 0;
    for (std::uint32_t seed = 1; seed <= 12; ++seed) {
        GridForest g = random_forest(seed, 2, 2, 1 + seed % 2, 4, 3, 0.3);
        g.balance();
        const LeafCells cells = detail::tree_leaf_cells(g);
        detail::BlockOffsets o1, o2;
        detail::RefinementClosure bounded(cells, o1), full(cells, o2);
        bounded.lookahead_budget = full.lookahead_budget = 1000000;
        full.bounded_lookahead = false;
        bounded.run();
        full.run();
        CHECK(bounded.total_splits() == full.total_splits());
        CHECK(bounded.original_splits() == full.original_splits());
        CHECK(bounded.lookahead_fixes() == full.lookahead_fixes());
        CHECK(bounded.lookahead_changed() == full.lookahead_changed());
        CHECK(o1 == o2);
        fixes += full.lookahead_fixes();
        changed += full.lookahead_changed();
    }
    CHECK(changed > 0);  // the trees exercise choices other than the estimate's
    MESSAGE("lookahead fixes " << fixes << ", " << changed << " of them not the estimate's choice");
}

namespace {
/// Split cells of the forest (its internal cells) with their min corner in x < one root (the half-box domain).
long splits_in_left_half(const GridForest& g) {
    long n = 0;
    for (const auto& c : g.cells) n += !c.leaf && c.min[0] < g.size(0);
    return n;
}
}  // namespace

TEST_CASE("domain: the lookahead and the offset trial count the splits inside it first, output valid") {
    long with_in = 0, without_in = 0, with_all = 0, without_all = 0;
    for (std::uint32_t seed = 1; seed <= 30; ++seed) {
        GridForest base = random_forest(seed, 2, 2, 1 + seed % 2, 4, 3, 0.3);
        base.balance();
        const long before = splits_in_left_half(base);
        GridForest g1 = base, g2 = base;
        ConformOptions with, without;
        // the left root column: roots are 2^max_level keys wide, and no cell straddles x = one root
        with.domain = [](const GridKey& corner, int, int max_level) { return corner[0] < (std::int64_t{1} << max_level); };
        const ConformResult r1 = conform_two_refinement(g1, with);
        const ConformResult r2 = conform_two_refinement(g2, without);
        with_in += splits_in_left_half(g1) - before;
        without_in += splits_in_left_half(g2) - before;
        with_all += r1.report.propagated_splits();
        without_all += r2.report.propagated_splits();
        const auto e = g1.extent();
        const auto c = hexgen_test::check_box_mesh(r1.mesh, Point::Zero(), Point(e[0], e[1], e[2]));
        CHECK_MESSAGE(c.ok, "seed " << seed << ": " << c.problem);
        CHECK(c.min_sj >= 0.2);
        CHECK(c.volume == doctest::Approx(e[0] * e[1] * e[2]).epsilon(1e-12));
    }
    MESSAGE("splits in the domain: with it " << with_in << ", without " << without_in << "; in all " << with_all << " / " << without_all);
    CHECK(with_in < without_in);  // the option does something, and what it does is fewer splits in the domain
}

TEST_CASE("domain: an empty domain chooses as the lookahead that runs every trial to its end") {
    // with no cell inside, every trial has 0 domain splits: the total decides, every trial runs to its end
    for (std::uint32_t seed = 1; seed <= 12; ++seed) {
        GridForest g = random_forest(seed, 2, 2, 1 + seed % 2, 4, 3, 0.3);
        g.balance();
        const LeafCells cells = detail::tree_leaf_cells(g);
        detail::BlockOffsets o1, o2;
        detail::RefinementClosure empty(cells, o1), full(cells, o2);
        empty.lookahead_budget = full.lookahead_budget = 1000000;
        empty.domain.assign(static_cast<std::size_t>(cells.num_leaves()), 0);
        full.bounded_lookahead = false;
        empty.run();
        full.run();
        CHECK(empty.domain_splits == 0);
        CHECK(empty.total_splits() == full.total_splits());
        CHECK(empty.original_splits() == full.original_splits());
        CHECK(empty.lookahead_changed() == full.lookahead_changed());
        CHECK(o1 == o2);
    }
    GridForest g = random_forest(3, 2, 2, 1, 4, 3, 0.3);
    g.balance();
    const LeafCells cells = detail::tree_leaf_cells(g);
    detail::BlockOffsets o;
    detail::RefinementClosure bad(cells, o);
    bad.domain.assign(3, 1);
    CHECK_THROWS_AS(bad.run(), Error);
}
