// Refinement criteria on analytic fields: error function, near surface, thin features, levels, regions, size
// field, combinators and the type-erased AnyCriterion.
#include <doctest/doctest.h>

#include <cmath>

#include "test_support.hpp"
#include "tree/tree_support.hpp"

using namespace hexgen;
using hexgen_test::box_of;

namespace {
/// A plane: exact linear distance, trilinear interpolation is exact.
struct PlaneField {
    Eigen::Vector3d n = Eigen::Vector3d(1, 2, 3).normalized();
    double d = 0.1;
    double signed_distance(const Point& p) const { return n.dot(p) - d; }
    double signed_distance(const Point& p, Eigen::Vector3d& g) const {
        g = n;
        return n.dot(p) - d;
    }
};
/// A thin slab |z - z0| < t (signed distance).
struct SlabField {
    double z0 = 0.013, t = 0.004;
    double signed_distance(const Point& p) const { return std::abs(p.z() - z0) - t; }
    double signed_distance(const Point& p, Eigen::Vector3d& g) const {
        g = Eigen::Vector3d(0, 0, p.z() >= z0 ? 1.0 : -1.0);
        return std::abs(p.z() - z0) - t;
    }
};
CellView cube_view(double lo, double hi, int level = 0) {
    CellView v;
    for (int i = 0; i < 8; ++i) {
        const auto& c = hex_topology::corner_coords[i];
        v.corners[i] = Point(c[0] ? hi : lo, c[1] ? hi : lo, c[2] ? hi : lo);
    }
    v.level = level;
    v.size = hi - lo;
    v.diagonal = std::sqrt(3.0) * (hi - lo);
    v.center = Point::Constant(0.5 * (lo + hi));
    return v;
}
bool crosses(const std::array<Point, 8>& c, const auto& field) {
    int neg = 0;
    for (const auto& p : c) neg += field.signed_distance(p) < 0;
    return neg > 0 && neg < 8;
}
}  // namespace

static_assert(Criterion<MinLevel>);
static_assert(Criterion<ErrorFunction<hexgen_test::SphereField>>);
static_assert(Criterion<AnyCriterion>);
static_assert(DistanceField<hexgen_test::TorusField>);

TEST_CASE("criteria: error function is zero for a plane and shrinks with the cell on a sphere") {
    PlaneField plane;
    const auto ef = error_function(plane, {.band = 0});
    CHECK(ef.error(cube_view(-1, 1)) == doctest::Approx(0).scale(1));
    CHECK_FALSE(ef(cube_view(-1, 1)));

    hexgen_test::SphereField sphere{Point::Zero(), 0.5};
    const auto es = error_function(sphere, {.tolerance = 0.01, .band = 0});
    const double e0 = es.error(cube_view(0.2, 0.6));
    const double e1 = es.error(cube_view(0.3, 0.5));
    const double e2 = es.error(cube_view(0.35, 0.45));
    CHECK(e0 > 0);
    CHECK(e1 < 0.5 * e0);  // second-order: ~1/4 per halving
    CHECK(e2 < 0.5 * e1);
    // relative (cell) versus absolute scale
    const auto abs = error_function(sphere, {.tolerance = 1e-3, .scale = ErrorScale::Absolute, .reference_length = 1.0, .band = 0});
    CHECK(abs(cube_view(0.2, 0.6)) == (e0 > 1e-3));
    // band: a cell far from the surface is not refined, whatever its error
    const auto banded = error_function(sphere, {.tolerance = 0.0});
    CHECK_FALSE(banded(cube_view(2.0, 2.5)));
    CHECK(banded(cube_view(0.2, 0.6)));
}

TEST_CASE_TEMPLATE("criteria: error-function refinement is curvature adaptive", P, CubeCell, RhombicCell) {
    // torus with a thin tube: the smallest leaves are found at the tube
    hexgen_test::TorusField torus{0.6, 0.12};
    Tree<P> tree(hexgen_test::make_policy<P>(box_of(-1, 1), 2), TreeOptions{.max_level = std::is_same_v<P, CubeCell> ? 6 : 4});
    tree.refine(error_function(torus, {.tolerance = 0.05}));
    std::size_t fine_near = 0, fine_far = 0;
    for (std::size_t h = 0; h < tree.num_leaves(); ++h) {
        const CellView v = tree.view(std::int32_t(h));
        const double d = std::abs(torus.signed_distance(v.center));
        if (v.level == tree.max_level()) (d <= 1.5 * v.diagonal + 1e-12 ? fine_near : fine_far)++;  // band 0.5 of the parent
    }
    CHECK(tree.max_level() == tree.options().max_level);
    CHECK(fine_near > 0);
    CHECK(fine_far == 0);
}

TEST_CASE_TEMPLATE("criteria: near-surface refines every crossed cell to its level", P, CubeCell, RhombicCell) {
    hexgen_test::SphereField sphere{Point(0.05, 0, 0), 0.55};
    Tree<P> tree(hexgen_test::make_policy<P>(box_of(-1, 1), 2), TreeOptions{.max_level = 6});
    const int level = std::is_same_v<P, CubeCell> ? 5 : 3;
    tree.refine(near_surface(sphere, level));
    std::size_t crossed = 0;
    for (std::size_t h = 0; h < tree.num_leaves(); ++h) {
        const auto c = tree.corners(std::int32_t(h));
        if (crosses(c, sphere)) {
            ++crossed;
            CHECK(tree.cell(std::int32_t(h)).level == level);
        }
    }
    CHECK(crossed > 20);
    CHECK(tree.max_level() == level);
}

TEST_CASE("criteria: thin features") {
    SlabField slab;
    const auto thin = thin_feature(slab, 10);
    // corners all outside the slab, on both sides: the surface comes back inside the cell
    CHECK(thin(cube_view(-1, 1)));
    // a plane crossing the cell once is not thin
    PlaneField plane;
    CHECK_FALSE(thin_feature(plane, 10)(cube_view(-1, 1)));
    // a sphere much smaller than the cell, inside it
    hexgen_test::SphereField small{Point(0.1, 0.1, 0.1), 0.05};
    CHECK(thin_feature(small, 10)(cube_view(-1, 1)));
    // level cap
    CHECK_FALSE(thin_feature(slab, 0)(cube_view(-1, 1)));
    // in a tree: the slab (far thinner than the coarse cells) is resolved down to the level
    Tree<CubeCell> tree(CubeCell(box_of(-1, 1)), TreeOptions{.max_level = 7});
    tree.refine(any_of(thin_feature(slab, 7), near_surface(slab, 7)));
    CHECK(tree.max_level() == 7);
    const std::int32_t h = tree.locate(Point(0.3, 0.3, slab.z0));
    CHECK(tree.cell(h).level == 7);
    // the error function alone at a coarse level does not see the slab (all corner distances agree)
    const auto ef = error_function(slab, {.tolerance = 0.05, .band = 0});
    CHECK(ef.error(cube_view(-1, 1)) >= 0);
}

namespace {
/// The half space z < 0 (inside) as the whole surface, and as the thin-triangle field: triangle 0 lies in
/// its plane z = 0.
struct HalfSpaceField {
    struct Hit {
        std::int64_t triangle;
        double distance;
    };
    double signed_distance(const Point& p) const { return p.z(); }
    double signed_distance(const Point& p, Eigen::Vector3d& g) const {
        g = Eigen::Vector3d::UnitZ();
        return p.z();
    }
    Hit closest_point(const Point& p) const { return {0, std::abs(p.z())}; }
};
CellView shifted(CellView v, double dz) {
    for (auto& c : v.corners) c.z() += dz;
    v.center.z() += dz;
    return v;
}
}  // namespace

TEST_CASE("criteria: thin part inner margin keeps the level change below the surface") {
    HalfSpaceField half;
    const std::vector<double> radius{0.01};  // thin: any cell of edge > 2 r / 4 wants splitting
    ThinPart<HalfSpaceField> tp{&half, &half, &radius, 10, 4.0, 0.0};
    const CellView c = cube_view(-0.05, 0.05, 3);  // edge 0.1, diagonal 0.173
    CHECK(tp(c));                                   // the surface crosses it
    // centre 0.3 below the surface: beyond one diagonal (0.173), within 0.5 x 0.173 + 0.5 x 5 x 0.1 = 0.337
    const CellView deep = shifted(c, -0.3);
    CHECK_FALSE(tp(deep));
    tp.inner_margin = 5.0;
    CHECK(tp(deep));
    // the margin is on the inside only: the same distance outside is left alone
    CHECK_FALSE(tp(shifted(c, 0.3)));
    // and it ends: 0.4 below the surface is beyond it
    CHECK_FALSE(tp(shifted(c, -0.4)));
}

TEST_CASE("criteria: levels, regions, size field, combinators, AnyCriterion") {
    CHECK(MinLevel{3}(cube_view(0, 1, 2)));
    CHECK_FALSE(MinLevel{3}(cube_view(0, 1, 3)));
    Box b;
    b.lo = Point::Constant(0.9);
    b.hi = Point::Constant(2);
    CHECK(InBox{b, 4}(cube_view(0, 1, 1)));
    CHECK_FALSE(InBox{b, 4}(cube_view(-1, 0.5, 1)));
    CHECK_FALSE(InBox{b, 1}(cube_view(0, 1, 1)));
    CHECK(InSphere{Point::Constant(1.5), 0.9, 3}(cube_view(0, 1, 0)));
    CHECK_FALSE(InSphere{Point::Constant(1.5), 0.8, 3}(cube_view(0, 1, 0)));
    const auto sf = size_field([](const Point& p) { return p.x() < 0 ? 0.1 : 1.0; });
    CHECK(sf(cube_view(-1, -0.5)));
    CHECK_FALSE(sf(cube_view(0.5, 1)));
    const auto both = all_of(MinLevel{5}, InBox{b, 9});
    CHECK(both(cube_view(0, 1, 0)));
    CHECK_FALSE(both(cube_view(-1, 0.5, 0)));
    const auto either = any_of(MinLevel{1}, InBox{b, 9});
    CHECK(either(cube_view(-1, 0.5, 0)));
    CHECK_FALSE(either(cube_view(-1, 0.5, 2)));
    int calls = 0;
    auto lambda = [&calls](const CellView& v) {
        ++calls;
        return v.level < 1;
    };
    AnyCriterion any = lambda;
    CHECK(any(cube_view(0, 1, 0)));
    CHECK_FALSE(any(cube_view(0, 1, 1)));
    CHECK(calls == 2);
    AnyCriterion empty;
    CHECK_FALSE(empty(cube_view(0, 1, 0)));
    // run-time composition
    std::vector<AnyCriterion> list{AnyCriterion(MinLevel{2}), AnyCriterion(InSphere{Point::Zero(), 0.1, 5})};
    auto composed = [&list](const CellView& v) {
        for (const auto& c : list)
            if (c(v)) return true;
        return false;
    };
    Tree<CubeCell> tree(CubeCell(box_of(-1, 1)), TreeOptions{.max_level = 6});
    tree.refine(AnyCriterion(composed));
    CHECK(tree.cell(tree.locate(Point(0.01, 0.01, 0.01))).level == 5);
    CHECK(tree.cell(tree.locate(Point(0.9, 0.9, 0.9))).level == 2);
    // regions in a tree
    Tree<RhombicCell> rt(RhombicCell(box_of(-1, 1), {.target_roots = 40}), TreeOptions{.max_level = 4});
    rt.refine(InSphere{Point(0.3, 0.2, 0.1), 0.05, 3});
    CHECK(rt.cell(rt.locate(Point(0.3, 0.2, 0.1))).level == 3);
    CHECK(rt.cell(rt.locate(Point(-0.8, -0.8, -0.8))).level == 0);
}
