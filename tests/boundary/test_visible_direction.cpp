// detail::visible_direction: the blending direction of the buffer layer at a boundary vertex whose
// area-averaged normal does not see every quad around it (RD tree cores).
#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include <hexgen/boundary/detail/visible_direction.hpp>

using namespace hexgen;

TEST_CASE("visible_direction keeps a positive preferred direction bit for bit") {
    const std::vector<Vec3> n{Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)};
    const Vec3 pref = Vec3(1, 1, 1).normalized();
    const Vec3 d = detail::visible_direction(n, pref);
    CHECK(d == pref);
}

TEST_CASE("visible_direction finds the max-min direction where the averaged normal fails") {
    // a large face tilted one way and a small face the other: the area-weighted mean leans so far towards the
    // large one that the small one is seen from behind, yet a direction seeing both exists
    const double a = 80.0 * M_PI / 180.0;
    const Vec3 n0(std::sin(a), 0, std::cos(a)), n1(-std::sin(a), 0, std::cos(a));
    const Vec3 mean = (10.0 * n0 + n1).normalized();
    const std::vector<Vec3> n{n0, n1};
    REQUIRE(detail::min_dot(n, mean) < 0);
    const Vec3 d = detail::visible_direction(n, mean);
    CHECK(d.norm() == doctest::Approx(1.0));
    CHECK(detail::min_dot(n, d) == doctest::Approx(std::cos(a)));  // the bisector (0, 0, 1)
    CHECK(d.z() == doctest::Approx(1.0));
    // three faces: the equal-angle direction
    const std::vector<Vec3> m{Vec3(1, 0, 0.2).normalized(), Vec3(0, 1, 0.2).normalized(), Vec3(-1, -1, 0.3).normalized()};
    const Vec3 e = detail::visible_direction(m, Vec3(1, 1, 0).normalized());
    CHECK(detail::min_dot(m, e) > 0.05);
    for (int i = 0; i < 200; ++i) {  // no sampled direction does better than the returned one
        const double th = 0.0314 * i, ph = 0.05 * i;
        const Vec3 r(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
        CHECK(detail::min_dot(m, r) <= detail::min_dot(m, e) + 1e-9);
    }
}

TEST_CASE("visible_direction returns a unit vector when no direction sees every face") {
    const std::vector<Vec3> n{Vec3(1, 0, 0), Vec3(-1, 0, 0), Vec3(0, 0, 1)};
    const Vec3 d = detail::visible_direction(n, Vec3(0, 0, 1));
    CHECK(d.norm() == doctest::Approx(1.0));
    CHECK(detail::min_dot(n, d) <= 0);
}
