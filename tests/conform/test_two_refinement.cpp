// Tests of the conform stage: the node-pattern table, the template data, the pillow + templates on
// every 2x2x2 configuration, on random multi-level trees, and the report.
#include <doctest/doctest.h>

#include <algorithm>
#include <random>
#include <set>

#include <hexgen/conform/two_refinement.hpp>
#include <hexgen/conform/validate.hpp>

#include "grid_forest.hpp"
#include "mesh_check.hpp"
#include "test_support.hpp"

using namespace hexgen;
using hexgen_test::GridForest;

namespace {

/// The 48 symmetries of the cube acting on octant indices.
std::vector<std::array<int, 8>> octant_symmetries() {
    std::vector<std::array<int, 8>> out;
    int perm[3] = {0, 1, 2};
    do {
        for (int flip = 0; flip < 8; ++flip) {
            std::array<int, 8> m{};
            for (int o = 0; o < 8; ++o) {
                int r = 0;
                for (int a = 0; a < 3; ++a) r |= (((o >> perm[a]) & 1) ^ ((flip >> a) & 1)) << a;
                m[o] = r;
            }
            out.push_back(m);
        }
    } while (std::next_permutation(perm, perm + 3));
    return out;
}

unsigned apply(const std::array<int, 8>& m, unsigned p) {
    unsigned r = 0;
    for (int o = 0; o < 8; ++o)
        if ((p >> o) & 1) r |= 1u << m[o];
    return r;
}

hexgen_test::MeshCheck check(const ConformResult& r, const GridForest& g) {
    const auto e = g.extent();
    return hexgen_test::check_box_mesh(r.mesh, Point::Zero(), Point(e[0], e[1], e[2]));
}

}  // namespace

TEST_CASE("node pattern table: 256 configurations, classes and pillowability") {
    const auto syms = octant_symmetries();
    REQUIRE(syms.size() == 48);
    int nonmanifold = 0, twisted = 0, unpillowable = 0;
    for (unsigned p = 0; p < 256; ++p) {
        const auto& inf = node_pattern(static_cast<std::uint8_t>(p));
        nonmanifold += !inf.manifold;
        twisted += inf.manifold && !inf.pillowable;
        unpillowable += !inf.pillowable;
        // invariant under the cube symmetries
        for (const auto& m : syms) {
            const auto& q = node_pattern(static_cast<std::uint8_t>(apply(m, p)));
            CHECK(q.manifold == inf.manifold);
            CHECK(q.pillowable == inf.pillowable);
            CHECK(q.num_components == inf.num_components);
        }
    }
    std::set<unsigned> classes, nm_classes;
    for (unsigned p = 0; p < 256; ++p) {
        unsigned best = 255;
        for (const auto& m : syms) best = std::min(best, apply(m, p));
        classes.insert(best);
        if (!node_pattern(static_cast<std::uint8_t>(p)).manifold) nm_classes.insert(best);
    }
    CHECK(nonmanifold == 128);  // note §4
    CHECK(twisted == 24);       // the chiral "screw"
    CHECK(classes.size() == 22);
    CHECK(nm_classes.size() == 11);
    // examples from the note's table (octant bits xyz -> index x | y<<1 | z<<2)
    auto bit = [](int x, int y, int z) { return 1u << (x | (y << 1) | (z << 2)); };
    CHECK(node_pattern(0).pillowable);
    CHECK(node_pattern(static_cast<std::uint8_t>(bit(0, 0, 0))).pillowable);                      // convex corner
    CHECK(!node_pattern(static_cast<std::uint8_t>(bit(1, 0, 0) | bit(0, 1, 0))).pillowable);      // edge touch
    CHECK(!node_pattern(static_cast<std::uint8_t>(bit(1, 1, 0) | bit(0, 0, 1))).pillowable);      // vertex touch
    CHECK(node_pattern(static_cast<std::uint8_t>(bit(1, 0, 0) | bit(0, 1, 0) | bit(0, 0, 1))).pillowable);  // 3 -> 2 copies
    CHECK(node_pattern(static_cast<std::uint8_t>(bit(1, 0, 0) | bit(0, 1, 0) | bit(0, 0, 1))).num_components == 2);
    const unsigned screw = bit(0, 0, 0) | bit(1, 0, 0) | bit(1, 1, 0) | bit(0, 0, 1);
    CHECK(node_pattern(static_cast<std::uint8_t>(screw)).manifold);
    CHECK(!node_pattern(static_cast<std::uint8_t>(screw)).pillowable);
    const unsigned checker = bit(0, 0, 0) | bit(1, 1, 0) | bit(1, 0, 1) | bit(0, 1, 1);
    CHECK(node_pattern(static_cast<std::uint8_t>(checker)).pillowable);
    CHECK(node_pattern(static_cast<std::uint8_t>(checker)).num_components == 4);
}

TEST_CASE("quarter template: positive hexes, conforming block of four, matching sides") {
    namespace T = two_refinement_template;
    for (int variant : {0, 1, 2}) {  // canonical, tuned (RD path), octree
        const bool tuned = variant > 0;
        // reference block: four mirrored quarters on [0,2]^2 x [0,1], fine side z = 0 (edge 1/2), coarse z = 1
        HexMesh m;
        std::map<std::array<long, 3>, Index> ids;
        auto node = [&](const Point& p) {
            std::array<long, 3> k{std::lround(p[0] * 1e6), std::lround(p[1] * 1e6), std::lround(p[2] * 1e6)};
            auto [it, fresh] = ids.try_emplace(k, m.num_points());
            if (fresh) m.points.push_back(p);
            return it->second;
        };
        double min_sj = 1;
        for (int qx = 0; qx < 2; ++qx)
            for (int qy = 0; qy < 2; ++qy) {
                Index id[T::num_nodes];
                for (int i = 0; i < T::num_nodes; ++i) {
                    const auto& r = variant == 2 ? T::nodes[i].octree : tuned ? T::nodes[i].tuned : T::nodes[i].canonical;
                    id[i] = node(Point(qx ? 2 - r[0] : r[0], qy ? 2 - r[1] : r[1], 0.5 * r[2]));
                }
                for (const auto& hx : T::hexes) {
                    Hex h;
                    const bool flip = qx != qy;
                    for (int j = 0; j < 8; ++j) h[j] = id[hx[flip ? (j + 4) % 8 : j]];
                    m.hexes.push_back(h);
                    const double q = scaled_jacobian(m.corners(m.num_hexes() - 1));
                    CHECK(q > 0);
                    min_sj = std::min(min_sj, q);
                }
            }
        CHECK(m.num_hexes() == 28);
        CHECK(m.num_points() == 58);  // note §3.2
        // boundary of the block: 16 fine quads below, 4 coarse above, 4 sides x 6 quads of the pair pattern
        compute_boundary(m);
        CHECK(m.boundary.size() == 16 + 4 + 4 * 6);
        const auto c = hexgen_test::check_box_mesh(m, Point(0, 0, 0), Point(2, 2, 0.5));
        CHECK(c.nonmanifold_faces == 0);
        CHECK(c.interior_boundary_quads == 0);
        CHECK(c.open_edges == 0);
        CHECK(std::abs(c.volume - 2.0) < 1e-12);
        MESSAGE(std::string(variant == 2 ? "octree" : tuned ? "tuned" : "canonical") << " block on slab 1/2: min SJ " << min_sj);
        CHECK(min_sj > (variant == 1 ? 0.34 : 0.2));
    }
}

TEST_CASE("octree template table: one side-face pattern on both block sides, mirror-plane nodes on their planes") {
    namespace T = two_refinement_template;
    const auto& n = T::nodes;
    // A.0 (Y = 0 side) and T0.a (X = 0 side) are the same side node in face coordinates (s, Z); so are B.0 / T0.1
    CHECK(n[3].octree[0] == n[12].octree[1]);
    CHECK(n[3].octree[2] == n[12].octree[2]);
    CHECK(n[3].octree[1] == 0.0);
    CHECK(n[12].octree[0] == 0.0);
    CHECK(n[4].octree[2] == n[19].octree[2]);
    for (int i = 0; i < T::num_nodes; ++i) {
        const TemplateNode& t = n[i];
        if (t.kind == TemplateNodeKind::Fine || t.kind == TemplateNodeKind::Copy) CHECK(t.octree == t.canonical);
        // nodes on a face or edge of the quarter stay on it (the fine face, the copies, the sides, the mirror planes)
        for (int a = 0; a < 3; ++a)
            if (t.canonical[a] == 0.0 || t.canonical[a] == 1.0) CHECK(t.octree[a] == t.canonical[a]);
        for (int a = 0; a < 3; ++a) {
            CHECK(t.octree[a] >= 0.0);
            CHECK(t.octree[a] <= 1.0);
        }
    }
}

namespace {
/// 4x4x4 macro cells (level 2 of one root, max level 4); the coarse level is 3; `pattern` refines 8 macro
/// cells of the 2x2x2 block at macro index `at`.
GridForest embedded_pattern(unsigned pattern, int at) {
    GridForest g(1, 1, 1, 4);
    g.refine_all_to(3);
    for (int o = 0; o < 8; ++o) {
        if (!((pattern >> o) & 1)) continue;
        const std::int64_t M = 4;  // macro edge in keys
        hexgen::GridKey lo{(at + (o & 1)) * M, (at + ((o >> 1) & 1)) * M, (at + ((o >> 2) & 1)) * M};
        g.refine_box_to(lo, {lo[0] + M, lo[1] + M, lo[2] + M}, 4);
    }
    return g;
}
}  // namespace

TEST_CASE("all 256 configurations of a 2x2x2 block, inside a coarser neighbourhood and at a domain corner") {
    double worst = 1;
    long failures = 0, fixes = 0;
    for (int at : {1, 0}) {
        for (unsigned p = 0; p < 256; ++p) {
            GridForest g = embedded_pattern(p, at);
            ConformOptions opt;
            ConformResult r = conform_two_refinement(g, opt);
            const auto c = check(r, g);
            if (!c.ok) {
                ++failures;
                if (failures < 5) MESSAGE("pattern " << p << " at " << at << ": " << c.problem);
            }
            CHECK(r.report.inverted_hexes == 0);
            worst = std::min(worst, c.min_sj);
            fixes += r.report.non_manifold_splits > 0;
            if (p == 0) CHECK(r.mesh.num_hexes() == 512);
        }
    }
    CHECK(failures == 0);
    MESSAGE("256 x 2 embedded configurations: worst min SJ " << worst << ", " << fixes << " needed non-manifold splits");
    CHECK(worst >= 0.2);  // before any smoothing (octree table; 0.139 with the tuned table)
}

TEST_CASE("local optimisation of the new nodes lifts the worst patterns above 0.2 and keeps the mesh valid") {
    // the worst configurations without optimisation (found by running all 512 cases)
    for (auto [p, at] : std::vector<std::pair<unsigned, int>>{{66, 1}, {40, 1}, {21, 1}, {198, 1}, {33, 0}, {255, 1}, {1, 1}, {7, 0}}) {
        GridForest g = embedded_pattern(p, at);
        ConformOptions opt;
        opt.smoothing_sweeps = 8;
        ConformResult r = conform_two_refinement(g, opt);
        const auto c = check(r, g);
        CHECK_MESSAGE(c.ok, c.problem);
        CHECK(r.report.min_scaled_jacobian == doctest::Approx(c.min_sj));
        CHECK(c.min_sj > 0.2);
    }
}
