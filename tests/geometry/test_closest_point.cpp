// Exact point-triangle distance, polyline projection, and SurfaceIndex closest points against brute force.
#include <doctest/doctest.h>

#include <random>

#include "hexgen/geometry/surface_index.hpp"
#include "model_loader.hpp"
#include "test_support.hpp"

using namespace hexgen;

namespace {

// Independent reference: plane projection if inside, otherwise the best of the three segments.
double reference_distance(const Point& p, const Point& a, const Point& b, const Point& c) {
    const Vec3 n = (b - a).cross(c - a);
    const double nn = n.squaredNorm();
    if (nn > 0) {
        const Point q = p - n * (n.dot(p - a) / nn);
        const double u = n.dot((c - b).cross(q - b)) / nn;
        const double v = n.dot((a - c).cross(q - c)) / nn;
        const double w = 1 - u - v;
        if (u >= 0 && v >= 0 && w >= 0) return (p - q).norm();
    }
    double best = std::numeric_limits<double>::infinity();
    const Point* v3[3] = {&a, &b, &c};
    for (int k = 0; k < 3; ++k) {
        const Point &s = *v3[k], &e = *v3[(k + 1) % 3];
        const double t = closest_point_on_segment(p, s, e);
        best = std::min(best, (p - (s + t * (e - s))).norm());
    }
    return best;
}

struct Brute {
    double distance = std::numeric_limits<double>::infinity();
    Index triangle = invalid_index;
};
Brute brute_force(const SurfaceIndex& idx, const Point& p) {
    const SurfaceMesh& s = idx.surface();
    Brute b;
    for (Index t = 0; t < s.num_triangles(); ++t) {
        if (!idx.uses_triangle(t)) continue;
        const Tri& tr = s.triangles[t];
        const double d = closest_point_on_triangle(p, s.points[tr[0]], s.points[tr[1]], s.points[tr[2]]).distance;
        if (d < b.distance) {
            b.distance = d;
            b.triangle = t;
        }
    }
    return b;
}

Point random_on_triangle(std::mt19937_64& rng, const Point& a, const Point& b, const Point& c) {
    std::uniform_real_distribution<double> U(0, 1);
    double u = U(rng), v = U(rng);
    if (u + v > 1) {
        u = 1 - u;
        v = 1 - v;
    }
    return a + u * (b - a) + v * (c - a);
}

}  // namespace

TEST_CASE("closest_point_on_triangle: every Voronoi region, against an independent reference") {
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> U(-2, 2);
    int counts[7] = {0, 0, 0, 0, 0, 0, 0};
    for (int it = 0; it < 200000; ++it) {
        const Point a(U(rng), U(rng), U(rng)), b(U(rng), U(rng), U(rng)), c(U(rng), U(rng), U(rng));
        if (is_degenerate_triangle(a, b, c)) continue;
        const Point p(U(rng), U(rng), U(rng));
        const ClosestPoint r = closest_point_on_triangle(p, a, b, c);
        const double ref = reference_distance(p, a, b, c);
        REQUIRE(r.distance == doctest::Approx(ref).epsilon(1e-12));
        // the barycentrics reproduce the point and match the feature
        const Point q = r.barycentric[0] * a + r.barycentric[1] * b + r.barycentric[2] * c;
        REQUIRE((q - r.point).norm() <= 1e-12 * 8);
        REQUIRE(std::abs(r.barycentric.sum() - 1) < 1e-12);
        ++counts[static_cast<int>(r.feature)];
        switch (r.feature) {
            case ClosestFeature::Face: REQUIRE(r.barycentric.minCoeff() >= 0); break;
            case ClosestFeature::Edge0: REQUIRE(r.barycentric[2] == 0); break;
            case ClosestFeature::Edge1: REQUIRE(r.barycentric[0] == 0); break;
            case ClosestFeature::Edge2: REQUIRE(r.barycentric[1] == 0); break;
            case ClosestFeature::Vertex0: REQUIRE(r.point == a); break;
            case ClosestFeature::Vertex1: REQUIRE(r.point == b); break;
            case ClosestFeature::Vertex2: REQUIRE(r.point == c); break;
        }
    }
    for (int f = 0; f < 7; ++f) CHECK(counts[f] > 100);  // every region was exercised

    // points exactly on the features
    const Point a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
    CHECK(closest_point_on_triangle(a, a, b, c).feature == ClosestFeature::Vertex0);
    CHECK(closest_point_on_triangle(b, a, b, c).feature == ClosestFeature::Vertex1);
    CHECK(closest_point_on_triangle(c, a, b, c).feature == ClosestFeature::Vertex2);
    CHECK(closest_point_on_triangle(Point(0.5, -1, 0), a, b, c).feature == ClosestFeature::Edge0);
    CHECK(closest_point_on_triangle(Point(1, 1, 3), a, b, c).feature == ClosestFeature::Edge1);
    CHECK(closest_point_on_triangle(Point(-1, 0.5, 0), a, b, c).feature == ClosestFeature::Edge2);
    const ClosestPoint f = closest_point_on_triangle(Point(0.25, 0.25, -2), a, b, c);
    CHECK(f.feature == ClosestFeature::Face);
    CHECK(f.distance == doctest::Approx(2.0));
    CHECK(f.barycentric.isApprox(Eigen::Vector3d(0.5, 0.25, 0.25)));
    // degenerate triangles: no NaN, distance to the segment
    const ClosestPoint d = closest_point_on_triangle(Point(0.5, 1, 0), a, b, Point(2, 0, 0));
    CHECK(std::isfinite(d.distance));
    CHECK(d.distance == doctest::Approx(1.0));
    const ClosestPoint z = closest_point_on_triangle(Point(0, 0, 1), a, a, a);
    CHECK(z.distance == doctest::Approx(1.0));
}

TEST_CASE("closest_point_on_polyline and on an edge list") {
    const std::vector<Point> line = {Point(0, 0, 0), Point(1, 0, 0), Point(1, 1, 0), Point(1, 1, 1)};
    CurvePoint c = closest_point_on_polyline(Point(0.3, -1, 0), line);
    CHECK(c.segment == 0);
    CHECK(c.t == doctest::Approx(0.3));
    CHECK(c.distance == doctest::Approx(1.0));
    c = closest_point_on_polyline(Point(2, 0.5, 0), line);
    CHECK(c.segment == 1);
    CHECK(c.t == doctest::Approx(0.5));
    CHECK(c.point.isApprox(Point(1, 0.5, 0)));
    c = closest_point_on_polyline(Point(1, 1, 5), line);
    CHECK(c.segment == 2);
    CHECK(c.t == 1.0);
    CHECK(c.distance == doctest::Approx(4.0));
    c = closest_point_on_polyline(Point(3, 4, 0), std::span<const Point>(line.data(), 1));
    CHECK(c.distance == doctest::Approx(5.0));
    CHECK_THROWS_AS(closest_point_on_polyline(Point(0, 0, 0), std::span<const Point>()), Error);
    const std::vector<std::array<Index, 2>> edges = {{2, 3}, {0, 1}};
    c = closest_point_on_edges(Point(0.3, -1, 0), line, edges);
    CHECK(c.segment == 1);
    CHECK(c.t == doctest::Approx(0.3));
    const std::vector<std::array<Index, 2>> bad = {{0, 9}};
    CHECK_THROWS_AS(closest_point_on_edges(Point(0, 0, 0), line, bad), Error);
}

TEST_CASE("SurfaceIndex closest point equals brute force on every closed model") {
    for (const char* name : hexgen_test::closed_models) {
        const auto path = hexgen_test::data_file(name);
        HEXGEN_REQUIRE_DATA(path);
        CAPTURE(std::string(name));
        const SurfaceMesh mesh = hexgen_test::load_model(path.string());
        const SurfaceIndex idx(mesh, SurfaceIndexOptions{.threads = 2});
        const SurfaceMesh& s = idx.surface();
        const Box box = idx.bounding_box();
        const double diag = idx.diagonal();
        const Index nt = s.num_triangles();
        // 100k points on the smallest models, about 5e6 / triangles (at least 100) on the others: the brute
        // force is O(triangles) per point (the benchmark runs the full sizes)
        const int n = nt <= 400 ? 100000 : std::clamp(static_cast<int>(5.0e6 / nt), 100, 10000);
        std::mt19937_64 rng(12345);
        std::uniform_real_distribution<double> U(0, 1), S(-0.02, 0.02);
        std::uniform_int_distribution<Index> T(0, nt - 1);
        std::vector<Point> pts;
        pts.reserve(n);
        for (int i = 0; i < n; ++i) {
            if (i % 2 == 0) {  // anywhere in the box enlarged by 10%
                const Vec3 e = box.hi - box.lo;
                pts.push_back(box.lo - 0.1 * e + Vec3(U(rng), U(rng), U(rng)).cwiseProduct(1.2 * e));
            } else {  // within 2% of the diagonal from the surface
                Index t = T(rng);
                while (!idx.uses_triangle(t)) t = T(rng);
                const Tri& tr = s.triangles[t];
                const Point q = random_on_triangle(rng, s.points[tr[0]], s.points[tr[1]], s.points[tr[2]]);
                pts.push_back(q + S(rng) * diag * Vec3(U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.5).normalized());
            }
        }
        std::vector<ClosestPoint> out(pts.size());
        idx.closest_points(pts, out, 2);
        int bad = 0;
        for (std::size_t i = 0; i < pts.size(); ++i) {
            const Brute b = brute_force(idx, pts[i]);
            const ClosestPoint& r = out[i];
            const bool ok = r.triangle != invalid_index &&
                            std::abs(r.distance - b.distance) <= 1e-12 * std::max(b.distance, 1e-300) &&
                            std::abs((pts[i] - r.point).norm() - r.distance) <= 1e-12 * diag;
            if (!ok && bad++ < 3) {
                MESSAGE("point " << i << ": index " << r.distance << " (tri " << r.triangle << "), brute "
                                 << b.distance << " (tri " << b.triangle << ")");
            }
        }
        CHECK(bad == 0);
        // single and batch calls agree, and the batch is the same on one thread
        std::vector<ClosestPoint> one(std::min<std::size_t>(pts.size(), 5000));
        idx.closest_points(std::span<const Point>(pts.data(), one.size()), one, 1);
        for (std::size_t i = 0; i < one.size(); i += 97) {
            CHECK(one[i].distance == out[i].distance);
            CHECK(one[i].triangle == out[i].triangle);
            CHECK(idx.closest_point(pts[i]).distance == out[i].distance);
        }

        // points exactly on vertices, edge points and face points of random triangles: distance ~ 0
        int bad_on = 0;
        const int n_on = std::clamp(static_cast<int>(3.0e6 / nt), 10, 300);
        for (int i = 0; i < n_on; ++i) {
            Index t = T(rng);
            while (!idx.uses_triangle(t)) t = T(rng);
            const Tri& tr = s.triangles[t];
            const Point &a = s.points[tr[0]], &b = s.points[tr[1]], &c = s.points[tr[2]];
            const Point on[3] = {i % 3 == 0 ? a : (i % 3 == 1 ? b : c), a + U(rng) * (b - a),
                                 random_on_triangle(rng, a, b, c)};
            for (const Point& q : on) {
                const ClosestPoint r = idx.closest_point(q);
                const Brute br = brute_force(idx, q);
                if (!(r.distance <= 1e-12 * diag) || !(std::abs(r.distance - br.distance) <= 1e-12 * diag)) ++bad_on;
            }
            // the exact vertex is found with distance 0
            if (idx.closest_point(a).distance != 0.0) ++bad_on;
        }
        CHECK(bad_on == 0);
    }
}

TEST_CASE("SurfaceIndex closest point with a maximum distance, on given triangles, projection") {
    const auto path = hexgen_test::data_file("sphere.off");
    HEXGEN_REQUIRE_DATA(path);
    const SurfaceIndex idx(hexgen_test::load_model(path.string()));
    const Point p(0, 0, 2);
    const ClosestPoint all = idx.closest_point(p);
    CHECK(all.distance == doctest::Approx(1.5).epsilon(0.01));
    CHECK(idx.closest_point(p, 1.0).triangle == invalid_index);
    const ClosestPoint within = idx.closest_point(p, 2.0);
    CHECK(within.triangle == all.triangle);
    CHECK(within.distance == all.distance);
    CHECK(idx.project(p) == all.point);
    CHECK(idx.unsigned_distance(p) == all.distance);
    // constrained to a few triangles: the best among them
    const std::vector<Index> some = {3, 17, 101};
    const ClosestPoint c = idx.closest_point_on_triangles(p, some);
    double best = 1e300;
    for (Index t : some) {
        const Tri& tr = idx.surface().triangles[t];
        best = std::min(best, closest_point_on_triangle(p, idx.surface().points[tr[0]], idx.surface().points[tr[1]],
                                                        idx.surface().points[tr[2]]).distance);
    }
    CHECK(c.distance == best);
    CHECK(std::find(some.begin(), some.end(), c.triangle) != some.end());
    CHECK_THROWS_AS(idx.closest_point_on_triangles(p, std::vector<Index>{}), Error);
    CHECK_THROWS_AS(idx.closest_point_on_triangles(p, std::vector<Index>{100000}), Error);
    std::vector<ClosestPoint> out(2);
    std::vector<Point> in(3, p);
    CHECK_THROWS_AS(idx.closest_points(in, out), Error);
    // batch with a bound per point (a Morton-ordered batch past 4096 points): the distance within it, +inf beyond
    std::vector<Point> q;
    std::vector<double> bound;
    for (int i = 0; i < 5000; ++i) {
        const double t = 0.37 * i, r = 0.2 + 2.0 * (i % 97) / 97.0;
        q.push_back(Point(r * std::cos(t) * std::sin(0.11 * i), r * std::sin(t) * std::sin(0.11 * i), r * std::cos(0.11 * i)));
        bound.push_back(i % 3 == 0 ? 0.0 : 0.05 + 0.5 * (i % 7) / 7.0);
    }
    std::vector<double> d(q.size());
    idx.distances_within(q, bound, d, 2);
    std::size_t found = 0;
    for (std::size_t i = 0; i < q.size(); ++i) {
        const ClosestPoint e = idx.closest_point(q[i]);
        if (e.distance < bound[i]) {
            CHECK(d[i] == e.distance);
            ++found;
        } else {
            CHECK(d[i] == std::numeric_limits<double>::infinity());
        }
    }
    CHECK(found > 500);
    CHECK(found < q.size() / 2);
    std::vector<double> two(2, 1.0), three(3);
    CHECK_THROWS_AS(idx.distances_within(in, two, three), Error);
    // closest_only: the same closest points as the full index without repair, and no winding numbers
    const SurfaceIndex full(hexgen_test::load_model(path.string()), {.repair_orientation = false, .threads = 2});
    const SurfaceIndex light(hexgen_test::load_model(path.string()), {.repair_orientation = false, .threads = 2, .closest_only = true});
    std::vector<ClosestPoint> cf(q.size()), cl(q.size());
    full.closest_points(q, cf, 2);
    light.closest_points(q, cl, 2);
    for (std::size_t i = 0; i < q.size(); ++i) {
        CHECK(cf[i].triangle == cl[i].triangle);
        CHECK(cf[i].point == cl[i].point);
        CHECK(cf[i].distance == cl[i].distance);
    }
    CHECK_THROWS_AS(light.winding_number(p), Error);
    CHECK_THROWS_AS(light.signed_distance(p), Error);
}
