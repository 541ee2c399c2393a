// Tests of the 3-refinement baselines (conform/three_refinement.hpp): each template alone, every subset of
// a 2x2x2 block inside a 4x4x4 grid (straight and perturbed), propagation counts, the pillowed variant.
#include <doctest/doctest.h>

#include <random>

#include <hexgen/conform/three_refinement.hpp>
#include <hexgen/conform/validate.hpp>

#include "test_support.hpp"

using namespace hexgen;

namespace {

HexMesh grid_mesh(int n, double jitter, unsigned seed) {
    HexMesh m;
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> d(-jitter, jitter);
    for (int z = 0; z <= n; ++z)
        for (int y = 0; y <= n; ++y)
            for (int x = 0; x <= n; ++x) {
                Point p(x, y, z);
                const bool inner = x > 0 && y > 0 && z > 0 && x < n && y < n && z < n;
                if (inner) p += Point(d(rng), d(rng), d(rng));
                m.points.push_back(p);
            }
    auto id = [n](int x, int y, int z) { return static_cast<Index>((z * (n + 1) + y) * (n + 1) + x); };
    for (int z = 0; z < n; ++z)
        for (int y = 0; y < n; ++y)
            for (int x = 0; x < n; ++x)
                m.hexes.push_back({id(x, y, z), id(x + 1, y, z), id(x + 1, y + 1, z), id(x, y + 1, z), id(x, y, z + 1),
                                   id(x + 1, y, z + 1), id(x + 1, y + 1, z + 1), id(x, y + 1, z + 1)});
    return m;
}

Index cell(int n, int x, int y, int z) { return static_cast<Index>((z * n + y) * n + x); }

void require_valid(const ConformResult& r, const std::string& what) {
    ValidateOptions vo;
    vo.threads = 1;
    const MeshValidity v = validate_mesh(r.mesh, vo);
    INFO(what << ": " << validity_problems(v));
    REQUIRE(v.ok());
    REQUIRE(r.report.inverted_hexes == 0);
    REQUIRE(r.report.min_scaled_jacobian > 0.0);
}

}  // namespace

TEST_CASE("three_refinement: every template is positive and has the documented size") {
    const auto& T = detail::ThreePatternTable::get();
    const std::size_t sizes[5] = {0, 4, 11, 22, 27};
    for (int k = 1; k <= 4; ++k) {
        const auto& tp = T.templates[k];
        CHECK(tp.hexes.size() == sizes[k]);
        HexMesh m;
        for (const auto& r : tp.nodes) m.points.emplace_back(r[0], r[1], r[2]);
        m.hexes = tp.hexes;
        for (Index h = 0; h < m.num_hexes(); ++h) CHECK(scaled_jacobian(m.corners(h)) > 0.1);
        ValidateOptions vo;
        vo.threads = 1;
        const MeshValidity v = validate_mesh(m, vo);
        INFO("template " << k << ": " << validity_problems(v));
        CHECK(v.ok());
    }
    // pattern table: 1 + 8 corners + 12 edges + 6 faces + 1 full = 28 template masks
    int n = 0;
    for (auto k : T.kind) n += k != detail::ThreeTemplateKind::none;
    CHECK(n == 28);
}

TEST_CASE("three_refinement: all 256 subsets of a 2x2x2 block conform (straight and perturbed grid)") {
    for (double jitter : {0.0, 0.15}) {
        const HexMesh m = grid_mesh(4, jitter, 7);
        for (int s = 1; s < 256; ++s) {
            std::vector<Index> req;
            for (int b = 0; b < 8; ++b)
                if (s >> b & 1) req.push_back(cell(4, 1 + (b & 1), 1 + (b >> 1 & 1), 1 + (b >> 2 & 1)));
            const ConformResult r = three_refinement(m, req);
            require_valid(r, "subset " + std::to_string(s) + " jitter " + std::to_string(jitter));
            CHECK(r.report.requested_splits == static_cast<std::int64_t>(req.size()));
        }
    }
}

TEST_CASE("three_refinement: counts on a single cell and propagation on an L") {
    const HexMesh m = grid_mesh(3, 0.0, 1);
    const Index c = cell(3, 1, 1, 1);
    const ConformResult r = three_refinement(m, std::span<const Index>(&c, 1));
    require_valid(r, "centre cell");
    // centre 27 + 6 face templates (22) + 12 edge templates (11) + 8 corner templates (4)
    CHECK(r.report.hexes_out == 27 + 6 * 22 + 12 * 11 + 8 * 4);
    CHECK(r.report.balance_splits == 0);
    // two cells touching along an edge only: the two hexes sharing faces with both get 6 marked nodes
    const Index two[2] = {cell(3, 0, 0, 1), cell(3, 1, 1, 1)};
    const ConformResult p = three_refinement(m, two);
    require_valid(p, "diagonal pair");
    CHECK(p.report.balance_splits >= 2);
}

TEST_CASE("three_refinement_pillowed: valid on manifold regions without any closure, also at the concave step of an L") {
    // the pillow hexes are thin (a quarter of the cell), so the perturbation is kept small
    for (double jitter : {0.0, 0.05}) {
        const HexMesh m = grid_mesh(4, jitter, 3);
        // a 2x2x1 slab and an L of three cells: both face-connected, manifold regions
        const std::vector<std::vector<Index>> regions{{cell(4, 1, 1, 1), cell(4, 2, 1, 1), cell(4, 1, 2, 1), cell(4, 2, 2, 1)},
                                                      {cell(4, 1, 1, 1), cell(4, 2, 1, 1), cell(4, 1, 2, 1)},
                                                      {cell(4, 0, 0, 0)}};
        for (const auto& req : regions) {
            const ConformResult r = three_refinement_pillowed(m, req);
            require_valid(r, "pillowed region of " + std::to_string(req.size()) + " jitter " + std::to_string(jitter));
            CHECK(r.report.balance_splits == 0);  // manifold regions: the L's concave step stays outside (pillowed)
            CHECK(r.report.pillow_nodes > 0);
            const ConformResult q = three_refinement(m, req);
            // the L propagates without a pillow
            if (req.size() == 3) CHECK(q.report.balance_splits > 0);
        }
    }
}

#include "grid_forest.hpp"
#include "mesh_check.hpp"

namespace {
hexgen_test::GridForest random_three_forest(std::uint32_t seed, int max_level) {
    const int nx = 1 + seed % 3, ny = 1 + (seed / 3) % 2, nz = 1 + (seed / 7) % 2;
    hexgen_test::GridForest g(nx, ny, nz, max_level);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> U(0, 1);
    const double p = seed % 2 ? 0.25 : 0.12;
    for (int r = 0; r < max_level; ++r) {
        std::vector<std::int32_t> pick;
        for (std::size_t i = 0; i < g.cells.size(); ++i)
            if (g.cells[i].leaf && g.cells[i].level < max_level && U(rng) < p) pick.push_back(static_cast<std::int32_t>(i));
        g.split_leaves(pick);
    }
    g.balance();
    return g;
}
}  // namespace

TEST_CASE("three_refinement_octree: random multi-level balanced trees give valid, exact-volume meshes") {
    int bad = 0;
    double worst = 1;
    std::int64_t propagated = 0;
    for (std::uint32_t seed = 1; seed <= 150; ++seed) {
        hexgen_test::GridForest g = random_three_forest(seed, seed % 5 == 0 ? 5 : 4);
        REQUIRE(g.is_balanced());
        const ConformResult r = three_refinement_octree(g.leaf_mesh());
        const auto e = g.extent();
        const auto c = hexgen_test::check_box_mesh(r.mesh, Point::Zero(), Point(e[0], e[1], e[2]));
        // the 3-adic nodes are not binary fractions: the volume sum is rounded (measured ~1e-12 relative at
        // depth 4), so the volume is checked at 1e-10 here, everything else exactly
        const double box = e[0] * e[1] * e[2];
        const bool only_volume = c.problem.rfind("volume off", 0) == 0 && std::abs(c.volume - box) <= 1e-10 * box;
        if (!c.ok && !only_volume) {
            ++bad;
            MESSAGE("seed " << seed << ": " << c.problem);
        }
        CHECK(r.report.inverted_hexes == 0);
        CHECK(r.report.hexes_out == r.mesh.num_hexes());
        CHECK(r.mesh.cell_attributes.at("level").size() == r.mesh.hexes.size());
        worst = std::min(worst, r.report.min_scaled_jacobian);
        propagated += r.report.balance_splits;
        if (seed % 10 == 1) {
            ValidateOptions vo;
            vo.threads = 1;
            const MeshValidity v = validate_mesh(r.mesh, vo);
            INFO("seed " << seed << ": " << validity_problems(v));
            CHECK(v.ok());
            CHECK(v.volumes_match());
        }
    }
    CHECK(bad == 0);
    CHECK(worst > 0.3);  // the templates' own minimum is 1/sqrt(10) = 0.316 on cubes
    MESSAGE("150 random trees: worst scaled Jacobian " << worst << ", 3-adic cells split by propagation " << propagated);
}

TEST_CASE("three_refinement_octree: a uniform tree is kept, one refined leaf is at least as fine") {
    hexgen_test::GridForest g(2, 2, 2, 3);
    {
        const ConformResult r = three_refinement_octree(g.leaf_mesh());
        CHECK(r.mesh.num_hexes() == 8);
        CHECK(r.report.template_hexes == 0);
    }
    g.split(0);  // one root -> 8 leaves of half the edge: the 3-adic cells there get a third of the edge
    g.balance();
    const ConformResult r = three_refinement_octree(g.leaf_mesh());
    const auto c = hexgen_test::check_box_mesh(r.mesh, Point::Zero(), Point(g.extent()[0], g.extent()[1], g.extent()[2]));
    INFO(c.problem);
    CHECK(c.ok);
    // root 0 split into 27; its 7 neighbours get the face (3), edge (3) and corner (1) templates
    CHECK(r.mesh.num_hexes() == 27 + 3 * 22 + 3 * 11 + 4);
    CHECK(r.report.balance_splits == 0);
}

TEST_CASE("three_refinement_octree: an RD-like (non-cube) leaf mesh is refused") {
    LeafMesh lm;
    lm.max_level = 0;
    lm.keys = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {2, 1, 1}, {0, 1, 1}};
    for (const auto& k : lm.keys) lm.points.emplace_back(double(k[0]), double(k[1]), double(k[2]));
    lm.hexes = {{0, 1, 2, 3, 4, 5, 6, 7}};
    lm.level = {0};
    lm.leaf = {0};
    lm.parent = {-1};
    lm.root = {0};
    CHECK_THROWS_AS(three_refinement_octree(lm), Error);
}

TEST_CASE("three_refinement_pillowed: random regions on a grid are valid (closure + quality guard)") {
    for (std::uint32_t seed = 1; seed <= 60; ++seed) {
        const HexMesh m = grid_mesh(6, seed % 3 == 0 ? 0.05 : 0.0, seed);
        std::mt19937 rng(seed);
        std::uniform_real_distribution<double> U(0, 1);
        std::vector<Index> req;
        for (int z = 1; z < 5; ++z)
            for (int y = 1; y < 5; ++y)
                for (int x = 1; x < 5; ++x)
                    if (U(rng) < 0.3) req.push_back(cell(6, x, y, z));
        const ConformResult r = three_refinement_pillowed(m, req);
        require_valid(r, "pillowed random region seed " + std::to_string(seed));
        CHECK(r.report.min_scaled_jacobian > 0.05);
    }
}
