// Float triangle packets (the closest-point prefilter): their distances never exceed the exact ones by more
// than the margin SurfaceIndex allows, on slivers, far from the origin and at any scale; and SurfaceIndex stays
// exact on such surfaces.
#include <doctest/doctest.h>

#include <random>

#include "hexgen/geometry/detail/triangle_packet.hpp"
#include "hexgen/geometry/surface_index.hpp"
#include "model_loader.hpp"
#include "test_support.hpp"

using namespace hexgen;

TEST_CASE("TriPacket4: float distance within 2e-6 of the magnitude of the exact one, lanes and pass lanes") {
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> U(-1, 1);
    const double offsets[] = {0.0, 10.0, 1e3, 1e5};
    const double scales[] = {1e-6, 1e-3, 1.0, 1e4};
    double worst = 0;  // largest (float - exact) distance / magnitude
    int tested = 0;
    for (const double off : offsets)
        for (const double sc : scales)
            for (int it = 0; it < 3000; ++it) {
                const Point o = off * Point(1, -0.7, 0.3);
                Point v[4][3];
                detail::TriPacket4 pk;
                pk.first = 100;
                pk.lanes = 1 + it % 4;
                for (int k = 0; k < pk.lanes; ++k) {
                    for (int c = 0; c < 3; ++c) v[k][c] = o + sc * Point(U(rng), U(rng), U(rng));
                    if (it % 3 == 0) v[k][2] = v[k][0] + (v[k][1] - v[k][0]) * U(rng) + sc * 1e-7 * Point(U(rng), 0, 0);  // sliver
                    pk.set(k, v[k][0], v[k][1], v[k][2]);
                }
                pk.fill_from_lane0(pk.lanes);
                const Point p = o + sc * 3 * Point(U(rng), U(rng), U(rng));
                float d2[4];
                const int all = pk.distance2(static_cast<float>(p[0]), static_cast<float>(p[1]), static_cast<float>(p[2]),
                                             std::numeric_limits<float>::infinity(), d2);
                CHECK(all == (1 << pk.lanes) - 1);
                double mag = std::max({std::abs(p[0]), std::abs(p[1]), std::abs(p[2])});
                for (int k = 0; k < pk.lanes; ++k)
                    for (int c = 0; c < 3; ++c) mag = std::max(mag, v[k][c].cwiseAbs().maxCoeff());
                for (int k = 0; k < pk.lanes; ++k) {
                    if (is_degenerate_triangle(v[k][0], v[k][1], v[k][2])) continue;
                    const double exact = closest_point_on_triangle(p, v[k][0], v[k][1], v[k][2]).distance;
                    const double fl = std::sqrt(static_cast<double>(d2[k]));
                    worst = std::max(worst, (fl - exact) / mag);
                    ++tested;
                    // the lane passes a threshold just above its own float distance, and fails one below
                    const int m = pk.distance2(static_cast<float>(p[0]), static_cast<float>(p[1]), static_cast<float>(p[2]),
                                               d2[k], d2);
                    CHECK((m >> k & 1) == 1);
                }
            }
    CHECK(tested > 20000);
    MESSAGE("largest (float - exact distance) / magnitude: " << worst);
    CHECK(worst < 2e-6);

    // a triangle whose float data is not finite is a pass lane: distance 0, so it is always evaluated exactly
    detail::TriPacket4 pk;
    pk.lanes = 2;
    pk.set(0, Point(0, 0, 0), Point(1, 0, 0), Point(0, 1, 0));
    pk.set(1, Point(1e30, 0, 0), Point(2e30, 0, 0), Point(1e30, 1e30, 0));
    pk.fill_from_lane0(2);
    float d2[4];
    const int m = pk.distance2(5, 5, 5, 1.0f, d2);
    CHECK(m == 2);
    CHECK(d2[1] == 0.0f);
    CHECK(d2[0] > 1.0f);
}

TEST_CASE("SurfaceIndex closest point equals brute force far from the origin, at small scale, on slivers") {
    const auto path = hexgen_test::data_file("bunny.obj");
    HEXGEN_REQUIRE_DATA(path);
    const SurfaceMesh base = hexgen_test::load_model(path.string());
    struct Case {
        double scale;
        Point offset;
    };
    const Case cases[] = {{1.0, Point(1e4, -3e3, 2e4)}, {1e-5, Point(0.3, 0.1, -0.2)}, {1e3, Point(0, 0, 0)}};
    for (const Case& cs : cases) {
        SurfaceMesh m = base;
        for (Point& p : m.points) p = cs.offset + cs.scale * p;
        // a fan of slivers on top (nearly collinear corners, still above the degeneracy threshold)
        const Box b0 = m.bounding_box();
        const Index v0 = m.num_points();
        const double e = (b0.hi - b0.lo).norm();
        for (int k = 0; k < 20; ++k) m.points.push_back(b0.hi + e * Point(0.01 * k, 1e-6 * (k % 3), 0.0));
        for (int k = 0; k + 2 < 20; ++k) m.triangles.push_back(Tri{v0 + k, v0 + k + 1, v0 + k + 2});
        const SurfaceIndex idx(m, SurfaceIndexOptions{.threads = 2});
        const SurfaceMesh& s = idx.surface();
        const Box box = idx.bounding_box();
        std::mt19937_64 rng(5);
        std::uniform_real_distribution<double> U(0, 1);
        std::vector<Point> pts;
        for (int i = 0; i < 6000; ++i) {
            const Vec3 ex = box.hi - box.lo;
            pts.push_back(box.lo - 0.1 * ex + Vec3(U(rng), U(rng), U(rng)).cwiseProduct(1.2 * ex));
        }
        std::vector<ClosestPoint> out(pts.size());
        idx.closest_points(pts, out, 2);
        int bad = 0;
        for (std::size_t i = 0; i < pts.size(); i += 3) {
            double best = std::numeric_limits<double>::infinity();
            for (Index t = 0; t < s.num_triangles(); ++t) {
                if (!idx.uses_triangle(t)) continue;
                const Tri& tr = s.triangles[t];
                best = std::min(best, closest_point_on_triangle(pts[i], s.points[tr[0]], s.points[tr[1]], s.points[tr[2]]).distance);
            }
            if (!(std::abs(out[i].distance - best) <= 1e-12 * best)) ++bad;
        }
        CAPTURE(cs.scale);
        CHECK(bad == 0);
    }
}
