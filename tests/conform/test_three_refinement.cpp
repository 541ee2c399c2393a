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

TEST_CASE("three_refinement_pillowed: valid on manifold regions; only the concave step of an L is closed") {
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
            CHECK(r.report.balance_splits == (req.size() == 3 ? 1 : 0));  // the L's notch joins the region
            CHECK(r.report.pillow_nodes > 0);
            const ConformResult q = three_refinement(m, req);
            // the L propagates without a pillow
            if (req.size() == 3) CHECK(q.report.balance_splits > 0);
        }
    }
}
