// CubeCell and RhombicCell: root tessellations (conforming, covering, orientation, scaled Jacobian), the RD
// split optimisation and its valence histogram, margins and root counts.
#include <doctest/doctest.h>

#include <hexgen/conform/validate.hpp>
#include <hexgen/quality/scaled_jacobian.hpp>

#include <cmath>
#include <map>
#include <random>
#include <sstream>

#include "test_support.hpp"
#include "tree/tree_support.hpp"

using namespace hexgen;

namespace {
Box test_box() {
    Box b;
    b.lo = Point(-0.7, -0.3, -0.45);
    b.hi = Point(0.9, 0.6, 0.5);
    return b;
}
std::string histogram_text(const std::vector<std::int64_t>& h) {
    std::ostringstream s;
    for (std::size_t v = 0; v < h.size(); ++v)
        if (h[v]) s << v << ":" << h[v] << " ";
    return s.str();
}
/// Every face of the mesh in 1 or 2 hexes, by exact keys of the leaf mesh.
std::map<std::array<GridKey, 4>, int> face_use(const LeafMesh& lm) {
    std::map<std::array<GridKey, 4>, int> use;
    for (const Hex& h : lm.hexes)
        for (const auto& f : hex_topology::faces) {
            std::array<GridKey, 4> k{lm.keys[h[f[0]]], lm.keys[h[f[1]]], lm.keys[h[f[2]]], lm.keys[h[f[3]]]};
            std::sort(k.begin(), k.end());
            ++use[k];
        }
    return use;
}
}  // namespace

TEST_CASE("rhombic cell: root tessellation is conforming, positive, SJ 4/3^1.5, covers the box") {
    const Box box = test_box();
    for (RdSplit split : {RdSplit::OneDirection, RdSplit::Optimized}) {
        RhombicCell rd(box, {.target_roots = 300, .split = split});
        CHECK(rd.roots().size() == 4 * rd.num_dodecahedra());
        Tree<RhombicCell> tree(rd);
        const LeafMesh lm = tree.leaf_mesh();
        // exact-key conformity: no face in more than two hexes, and the boundary faces close up
        std::size_t once = 0, twice = 0, more = 0;
        for (const auto& [k, n] : face_use(lm)) (n == 1 ? once : n == 2 ? twice : more)++;
        CHECK(more == 0);
        CHECK(twice > once / 2);
        const HexMesh hm = to_hex_mesh(tree);
        const MeshValidity v = validate_mesh(hm);
        INFO(to_text(v));
        CHECK(v.ok());
        CHECK(v.conforming());
        CHECK(v.inverted_hexes == 0);
        CHECK(v.volumes_match());
        CHECK(v.components.size() == 1);
        // every rhombohedron: scaled Jacobian 4/3^1.5 and positive
        const double sj = 4.0 / std::pow(3.0, 1.5);
        double lo = 1, hi = -1;
        for (Index h = 0; h < hm.num_hexes(); ++h) {
            const double q = scaled_jacobian(hm.corners(h));
            lo = std::min(lo, q);
            hi = std::max(hi, q);
        }
        CHECK(lo == doctest::Approx(sj).epsilon(1e-12));
        CHECK(hi == doctest::Approx(sj).epsilon(1e-12));
        CHECK(sj == doctest::Approx(0.7698).epsilon(1e-4));
        // covers the box: random points of the box are located in a root that contains them
        std::mt19937_64 rng(3);
        std::uniform_real_distribution<double> u(0, 1);
        int ok = 0;
        for (int s = 0; s < 2000; ++s) {
            const Point x = box.lo + (box.hi - box.lo).cwiseProduct(Point(u(rng), u(rng), u(rng)));
            const std::int32_t r = rd.locate_root(x);
            REQUIRE(r >= 0);
            ok += hexgen_test::inside_closed(tree.corners(tree.locate(x)), x, 1e-9);
        }
        CHECK(ok == 2000);
        // the corners of the box too
        for (int q = 0; q < 8; ++q) {
            const Point x(q & 1 ? box.hi.x() : box.lo.x(), q & 2 ? box.hi.y() : box.lo.y(), q & 4 ? box.hi.z() : box.lo.z());
            CHECK(rd.locate_root(x) >= 0);
        }
        // uniform refinement of a conforming tessellation stays conforming
        tree.refine_uniform(1);
        const MeshValidity v1 = validate_mesh(to_hex_mesh(tree));
        CHECK(v1.ok());
        CHECK(v1.volumes_match());
    }
}

TEST_CASE("rhombic cell: optimised splitting improves the valence histogram (paper Table 1)") {
    const Box box = test_box();
    const RhombicCell one(box, {.target_roots = 800, .split = RdSplit::OneDirection});
    const RhombicCell opt(box, {.target_roots = 800, .split = RdSplit::Optimized});
    REQUIRE(one.num_dodecahedra() == opt.num_dodecahedra());
    const ValenceHistogram h1 = rd_valence_histogram(one);
    const ValenceHistogram h2 = rd_valence_histogram(opt);
    MESSAGE("RD roots: " << one.roots().size() << " rhombohedra from " << one.num_dodecahedra() << " dodecahedra");
    MESSAGE("one-direction, all vertices:      " << histogram_text(h1.all));
    MESSAGE("optimised,     all vertices:      " << histogram_text(h2.all));
    MESSAGE("one-direction, interior vertices: " << histogram_text(h1.interior));
    MESSAGE("optimised,     interior vertices: " << histogram_text(h2.interior));
    auto at = [](const std::vector<std::int64_t>& h, std::size_t v) { return v < h.size() ? h[v] : 0; };
    // one direction: interior (+-1,+-1,+-1)-type nodes have valence 4 or 12 only, never 8
    CHECK(at(h1.interior, 8) == 0);
    CHECK(at(h2.interior, 8) > 0);
    CHECK(h2.interior_irregular() < h1.interior_irregular());
    // the total count of vertices does not depend on the split
    std::int64_t n1 = 0, n2 = 0;
    for (auto c : h1.all) n1 += c;
    for (auto c : h2.all) n2 += c;
    CHECK(n1 == n2);
    // deterministic
    const RhombicCell again(box, {.target_roots = 800, .split = RdSplit::Optimized});
    for (std::size_t i = 0; i < opt.num_dodecahedra(); ++i) REQUIRE(opt.split(i) == again.split(i));
}

TEST_CASE("rhombic cell: lattice and split tables") {
    for (int s = 0; s < 2; ++s) {
        const auto cells = RhombicCell::split_cells(IVec3{4, 0, 0}, s);
        for (const RootCell& rc : cells) {
            CHECK(rc.corner == IVec3{4, 0, 0});
            Eigen::Matrix3d A;
            for (int i = 0; i < 3; ++i)
                for (int j = 0; j < 3; ++j) A(i, j) = double(rc.axes[j][i]);
            CHECK(A.determinant() == doctest::Approx(4.0));
            for (int j = 0; j < 3; ++j) CHECK(A.col(j).squaredNorm() == doctest::Approx(3.0));
            // far corner is a (+-1,+-1,+-1) node of the chosen parity
            const Eigen::Vector3d t = A.col(0) + A.col(1) + A.col(2);
            const int minus = (t[0] < 0) + (t[1] < 0) + (t[2] < 0);
            CHECK((minus & 1) == s);
            CHECK(t.cwiseAbs() == Eigen::Vector3d(1, 1, 1));
        }
    }
    // RD centres: all even and x+y+z = 0 mod 4
    const RhombicCell rd(test_box(), {.target_roots = 100});
    for (std::size_t i = 0; i < rd.num_dodecahedra(); ++i) {
        const IVec3 c = rd.centre(i);
        CHECK(c[0] % 2 == 0);
        CHECK(c[1] % 2 == 0);
        CHECK(c[2] % 2 == 0);
        CHECK(((c[0] + c[1] + c[2]) % 4 + 4) % 4 == 0);
    }
}

TEST_CASE("cube cell: single root with margin, grids of roots, explicit edge") {
    const Box box = test_box();
    const double diag = box.diagonal();
    {
        const CubeCell c(box);
        CHECK(c.roots().size() == 1);
        const Box d = c.domain();
        for (int k = 0; k < 3; ++k) {
            CHECK(d.lo[k] <= box.lo[k] - 0.05 * diag + 1e-12);
            CHECK(d.hi[k] >= box.hi[k] + 0.05 * diag - 1e-12);
        }
        CHECK(c.root_edge() == doctest::Approx((box.hi - box.lo).maxCoeff() + 0.1 * diag));
    }
    {
        const CubeCell c(box, {.finest_level = 4});
        const Box d = c.domain();
        const double cell = c.root_edge() / 16;
        for (int k = 0; k < 3; ++k) CHECK(d.lo[k] <= box.lo[k] - 0.05 * diag - cell + 1e-9);
    }
    {
        const CubeCell c(box, {.max_roots = 8});
        CHECK(c.roots().size() <= 8);
        CHECK(c.roots().size() >= 2);
        const IVec3 n = c.grid_size();
        CHECK(std::size_t(n[0] * n[1] * n[2]) == c.roots().size());
        Tree<CubeCell> tree(c);
        const MeshValidity v = validate_mesh(to_hex_mesh(tree));
        CHECK(v.ok());
    }
    {
        const CubeCell c(box, {.root_edge = 0.25});
        CHECK(c.root_edge() == 0.25);
        const IVec3 n = c.grid_size();
        CHECK(n[0] == 8);  // 1.6 + 2*margin over 0.25
        std::mt19937_64 rng(5);
        std::uniform_real_distribution<double> u(0, 1);
        for (int s = 0; s < 200; ++s) {
            const Point x = box.lo + (box.hi - box.lo).cwiseProduct(Point(u(rng), u(rng), u(rng)));
            const std::int32_t r = c.locate_root(x);
            REQUIRE(r >= 0);
            const RootCell& rc = c.roots()[r];
            const Point lo = c.origin() + c.unit() * Point(double(rc.corner[0]), double(rc.corner[1]), double(rc.corner[2]));
            CHECK(((x - lo).array() >= -1e-12).all());
            CHECK(((x - lo).array() <= c.unit() + 1e-12).all());
        }
        CHECK(c.locate_root(Point(10, 10, 10)) == -1);
    }
    CHECK_THROWS_AS(CubeCell(Box{}), Error);
    CHECK_THROWS_AS(RhombicCell(Box{}), Error);
}

TEST_CASE("cube cell: uniform octree is a conforming grid of unit-SJ cubes") {
    Tree<CubeCell> tree(CubeCell(test_box(), {.max_roots = 2}), TreeOptions{.max_level = 3});
    tree.refine_uniform(2);
    const HexMesh hm = to_hex_mesh(tree);
    CHECK(hm.num_hexes() == static_cast<Index>(64 * tree.num_roots()));
    const MeshValidity v = validate_mesh(hm);
    CHECK(v.ok());
    for (Index h = 0; h < hm.num_hexes(); ++h) REQUIRE(scaled_jacobian(hm.corners(h)) == doctest::Approx(1.0));
}
