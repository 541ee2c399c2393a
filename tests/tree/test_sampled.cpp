// Sampled refinement (Tree::refine with a SampledCriterion): the tree-evaluated, cached, batched distance
// samples give the same tree as the point-by-point criteria, on any thread count, with fewer queries.
#include <doctest/doctest.h>

#include <hexgen/geometry/surface_index.hpp>

#include <atomic>
#include <cmath>
#include <vector>

#include "test_support.hpp"
#include "tree/tree_support.hpp"

using namespace hexgen;
using hexgen_test::box_of;

namespace {
/// Torus field that counts its point queries (thread-safe).
struct CountingTorus {
    hexgen_test::TorusField f;
    mutable std::atomic<std::size_t> calls{0};
    double signed_distance(const Point& p) const {
        ++calls;
        return f.signed_distance(p);
    }
    double signed_distance(const Point& p, Eigen::Vector3d& g) const {
        ++calls;
        return f.signed_distance(p, g);
    }
};

/// Closed UV sphere (poles shared), outward triangles.
SurfaceMesh uv_sphere(double r, int n) {
    SurfaceMesh m;
    const double pi = 3.14159265358979323846;
    m.points.push_back(Point(0, 0, -r));
    for (int i = 1; i < n; ++i)
        for (int j = 0; j < 2 * n; ++j) {
            const double t = pi * i / n, ph = pi * j / n;
            m.points.push_back(Point(r * std::sin(t) * std::cos(ph), r * std::sin(t) * std::sin(ph), -r * std::cos(t)));
        }
    m.points.push_back(Point(0, 0, r));
    const Index top = static_cast<Index>(m.points.size() - 1);
    auto at = [&](int i, int j) { return static_cast<Index>(1 + (i - 1) * 2 * n + (j % (2 * n))); };
    for (int j = 0; j < 2 * n; ++j) m.triangles.push_back(Tri{0, at(1, j + 1), at(1, j)});
    for (int i = 1; i + 1 < n; ++i)
        for (int j = 0; j < 2 * n; ++j) {
            m.triangles.push_back(Tri{at(i, j), at(i, j + 1), at(i + 1, j + 1)});
            m.triangles.push_back(Tri{at(i, j), at(i + 1, j + 1), at(i + 1, j)});
        }
    for (int j = 0; j < 2 * n; ++j) m.triangles.push_back(Tri{top, at(n - 1, j), at(n - 1, j + 1)});
    return m;
}

template <class P>
std::vector<TreeCell> leaves_of(const Tree<P>& t) {
    return {t.leaves().begin(), t.leaves().end()};
}
bool same(const std::vector<TreeCell>& a, const std::vector<TreeCell>& b) {
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i)
        if (a[i].morton != b[i].morton || a[i].root != b[i].root || a[i].level != b[i].level) return false;
    return true;
}
}  // namespace

static_assert(SampledCriterion<ErrorFunction<hexgen_test::TorusField>>);
static_assert(SampledCriterion<NearSurface<hexgen_test::TorusField>>);
static_assert(SampledCriterion<ThinFeature<hexgen_test::TorusField>>);
static_assert(SampledCriterion<AnyOf<MinLevel, ErrorFunction<hexgen_test::TorusField>>>);
static_assert(!SampledCriterion<AnyOf<MinLevel, MaxLevel>>);
static_assert(!SampledCriterion<AnyCriterion>);
static_assert(unit_gradient_field<SurfaceIndex>::value);
static_assert(!unit_gradient_field<hexgen_test::TorusField>::value);

TEST_CASE_TEMPLATE("sampled refinement equals point-by-point refinement", P, CubeCell, RhombicCell) {
    hexgen_test::TorusField torus{1.0, 0.3};
    const auto policy = hexgen_test::make_policy<P>(box_of(-1.5, 1.5), 2);
    const auto ef = error_function(torus, {.tolerance = 0.02});
    auto crit = any_of(MinLevel{1}, near_surface(torus, 3), ef, thin_feature(torus, 5, 4));

    Tree<P> plain(policy, {.max_level = 5, .threads = 2});
    plain.refine([&](const CellView& v) { return crit(v); });  // a plain callable: point queries
    CHECK(plain.last_refine_stats().signed_queries == 0);

    Tree<P> sampled(policy, {.max_level = 5, .threads = 2});
    sampled.refine(crit);
    const RefineStats& st = sampled.last_refine_stats();
    CHECK(st.sampled > 0);
    CHECK(st.evaluated > st.sampled);
    CHECK(st.cache_hits > 0);
    // each distinct stencil point once: far fewer than 27 per sampled cell
    CHECK(st.signed_queries + st.sign_queries < 27 * st.sampled / 2);
    CHECK(plain.num_leaves() > 1000);
    CHECK(same(leaves_of(plain), leaves_of(sampled)));

    SUBCASE("error function alone, band off") {
        const auto all = error_function(torus, {.tolerance = 0.05, .band = 0});
        Tree<P> a(policy, {.max_level = 4, .threads = 1});
        a.refine([&](const CellView& v) { return all(v); });
        Tree<P> b(policy, {.max_level = 4, .threads = 1});
        b.refine(all);
        CHECK(b.last_refine_stats().sampled == b.last_refine_stats().evaluated);
        CHECK(same(leaves_of(a), leaves_of(b)));
    }
}

TEST_CASE("sampled refinement: fewer field queries than point-by-point, same tree") {
    CountingTorus field;
    const auto ef = error_function(field, {.tolerance = 0.02});
    const auto policy = hexgen_test::make_policy<CubeCell>(box_of(-1.5, 1.5), 1);
    Tree<CubeCell> plain(policy, {.max_level = 6, .threads = 2});
    plain.refine([&](const CellView& v) { return ef(v); });
    const std::size_t plain_calls = field.calls.exchange(0);
    Tree<CubeCell> sampled(policy, {.max_level = 6, .threads = 2});
    sampled.refine(ef);
    const std::size_t sampled_calls = field.calls.load();
    MESSAGE("field queries: point-by-point " << plain_calls << ", sampled " << sampled_calls << " (of which "
                                             << sampled.last_refine_stats().unsigned_queries << " centres, "
                                             << sampled.last_refine_stats().signed_queries << " stencil)");
    CHECK(same(leaves_of(plain), leaves_of(sampled)));
    // the torus has no unit-gradient declaration: the tree evaluates gradients with the stencil values
    CHECK(2 * sampled_calls < plain_calls);
}

TEST_CASE_TEMPLATE("sampled refinement is independent of the thread count", P, CubeCell, RhombicCell) {
    const SurfaceMesh s = uv_sphere(1.0, 24);
    const SurfaceIndex index(s);
    const auto policy = hexgen_test::make_policy<P>(index.bounding_box(), 2);
    std::vector<TreeCell> ref;
    RefineStats ref_stats;
    for (int threads : {1, 2, 3}) {
        Tree<P> t(policy, {.max_level = 6, .threads = threads});
        t.refine(any_of(MinLevel{1}, error_function(index, {.tolerance = 0.005})));
        if (threads == 1) {
            ref = leaves_of(t);
            ref_stats = t.last_refine_stats();
            CHECK(ref.size() > 1000);
            CHECK(ref_stats.sampled > 0);
            continue;
        }
        CHECK(same(ref, leaves_of(t)));
        CHECK(t.last_refine_stats().signed_queries == ref_stats.signed_queries);
        CHECK(t.last_refine_stats().unsigned_queries == ref_stats.unsigned_queries);
    }
    // the sampled decisions equal the point-by-point ones on this model
    Tree<P> plain(policy, {.max_level = 6, .threads = 2});
    const auto crit = any_of(MinLevel{1}, error_function(index, {.tolerance = 0.005}));
    plain.refine([&](const CellView& v) { return crit(v); });
    CHECK(same(ref, leaves_of(plain)));
}
