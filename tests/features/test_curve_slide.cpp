// Tests of the sliding constraint of feature chain nodes in the quality passes (quality/curve_slide.hpp).
#include <doctest/doctest.h>

#include <cmath>

#include <hexgen/features/detect_features.hpp>
#include <hexgen/geometry/surface_index.hpp>
#include <hexgen/quality/curve_slide.hpp>
#include <hexgen/quality/geometric_flow.hpp>
#include <hexgen/quality/improve.hpp>
#include <hexgen/quality/mean_ascent.hpp>
#include <hexgen/quality/optimize.hpp>
#include <hexgen/quality/patch_optimize.hpp>
#include <hexgen/quality/scaled_jacobian.hpp>

#include "../boundary/analytic_surfaces.hpp"
#include "box_triangles.hpp"

using namespace hexgen;

namespace {
constexpr int n = 4;
constexpr double h = 1.0 / n;
int outer(Index v) {  // grid point on 0 (inside / face), 2 (box edge) or 3 (box corner) outer layers
    const int i = v % (n + 1), j = (v / (n + 1)) % (n + 1), k = v / ((n + 1) * (n + 1));
    return (i == 0 || i == n) + (j == 0 || j == n) + (k == 0 || k == n);
}
Index id(int i, int j, int k) { return i + (n + 1) * (j + (n + 1) * k); }

// The unit box filled by an n^3 grid whose box-edge nodes were moved along their edges (still on them): the
// node next to a corner on two parallel edges, in opposite directions, so no placement of the free vertices
// makes every hex a box again. locked = edge and corner nodes; slide = the edge nodes on their box edge.
struct Setup {
    SurfaceMesh box = hexgen_test::box_triangles(1, 1, 1);
    FeatureSet fs = detect_features(box);
    HexMesh mesh = hexgen_test::uniform_grid(Point(0, 0, 0), h, {n, n, n});
    std::vector<std::uint8_t> locked;
    CurveSlide slide;
    Setup() {
        mesh.points[id(1, 0, 0)].x() += 0.6 * h;
        mesh.points[id(1, n, 0)].x() -= 0.6 * h;
        mesh.points[id(0, 1, n)].y() += 0.5 * h;
        compute_boundary(mesh);
        for (const FeatureCurve& c : fs.curves) slide.add_curve(c.points);
        locked.assign(mesh.points.size(), 0);
        for (Index v = 0; v < mesh.num_points(); ++v) {
            if (outer(v) < 2) continue;
            locked[v] = 1;
            if (outer(v) == 3) continue;
            for (std::size_t c = 0; c < fs.curves.size(); ++c)
                if (closest_point_on_polyline(mesh.points[v], fs.curves[c].points).distance < 1e-12) slide.set(v, static_cast<Index>(c));
        }
    }
    double min_sj() const {
        double m = 1;
        for (Index hI = 0; hI < mesh.num_hexes(); ++hI) m = std::min(m, scaled_jacobian(mesh.corners(hI)));
        return m;
    }
    // every sliding node lies on its curve, the other locked nodes did not move
    void check_constraint(const HexMesh& start) const {
        for (Index v = 0; v < mesh.num_points(); ++v) {
            if (!locked[v]) continue;
            if (slide.slides(v)) CHECK(closest_point_on_polyline(mesh.points[v], slide.curve(slide.curve_of(v))).distance < 1e-9);
            else CHECK(mesh.points[v] == start.points[v]);
        }
    }
};
}  // namespace

TEST_CASE("curve slide: tangent, projection and bad input") {
    CurveSlide s;
    CHECK_THROWS_AS(s.add_curve({Point(0, 0, 0)}), Error);
    const Index c = s.add_curve({Point(0, 0, 0), Point(1, 0, 0), Point(1, 1, 0)});
    CHECK_THROWS_AS(s.set(0, 5), Error);
    CHECK_THROWS_AS(s.set(-1, c), Error);
    s.set(3, c);
    CHECK(s.slides(3));
    CHECK_FALSE(s.slides(2));
    CHECK_FALSE(s.slides(100));
    CHECK(s.size() == 1);
    CHECK(std::abs(s.tangent(3, Point(0.5, 0.1, 0)).x()) == doctest::Approx(1.0));
    // a move across the curve is dropped, one along it is kept and stays on the curve
    const Point a = s.move(3, Point(0.5, 0, 0), Vec3(0.1, 0.3, 0.2));
    CHECK((a - Point(0.6, 0, 0)).norm() < 1e-12);
    // past the bend: back onto the second segment
    const Point b = s.move(3, Point(0.9, 0, 0), Vec3(0.3, 0, 0));
    CHECK(closest_point_on_polyline(b, s.curve(c)).distance < 1e-12);
    // a vertex that does not slide is left where it is
    CHECK(s.project(2, Point(5, 5, 5)) == Point(5, 5, 5));
    CHECK(s.along(2, Point(0, 0, 0), Vec3(1, 1, 1)).norm() == 0);
}

TEST_CASE("improve_quality: sliding chain nodes reach a better minimum than locked ones and stay on their curves") {
    Setup locked_run, slide_run;
    const SurfaceIndex index(locked_run.box);
    const double start = locked_run.min_sj();
    REQUIRE(start < 0.9);
    ImproveOptions o;
    o.threads = 2;
    o.max_seconds = 0;
    o.feature_angle_deg = 180;
    o.pillow = PillowMode::never;
    o.locked = locked_run.locked;
    const HexMesh before = locked_run.mesh;
    improve_quality(locked_run.mesh, index, o);
    locked_run.check_constraint(before);
    o.slide = &slide_run.slide;
    improve_quality(slide_run.mesh, index, o);
    slide_run.check_constraint(before);
    // locked: the displaced edge nodes hold skewed hexes; sliding: they move back along the edges
    CHECK(slide_run.min_sj() > locked_run.min_sj() + 0.05);
    CHECK(slide_run.min_sj() > 0.95);
    // the corners did not move, the nodes slid
    CHECK(slide_run.mesh.points[id(1, 0, 0)].x() < before.points[id(1, 0, 0)].x() - 0.1 * h);
}

TEST_CASE("every pass with a slide keeps the nodes on their curves and does not lower the minimum") {
    auto run = [](auto&& pass) {
        Setup s;
        const SurfaceIndex index(s.box);
        const HexMesh before = s.mesh;
        const double m0 = s.min_sj();
        pass(s, index);
        s.check_constraint(before);
        CHECK(s.min_sj() >= m0 - 1e-12);
        return s.min_sj() - m0;
    };
    double gain = 0;
    gain += run([](Setup& s, const SurfaceIndex& index) {
        GeometricFlowOptions o;
        o.locked = s.locked, o.slide = &s.slide, o.threads = 2, o.max_seconds = 0;
        geometric_flow(s.mesh, index, o);
    });
    gain += run([](Setup& s, const SurfaceIndex& index) {
        OptimizeOptions o;
        o.locked = s.locked, o.slide = &s.slide, o.threads = 2, o.max_seconds = 0;
        optimize_worst(s.mesh, index, o);
    });
    gain += run([](Setup& s, const SurfaceIndex& index) {
        PatchOptimizeOptions o;
        o.locked = s.locked, o.slide = &s.slide, o.threads = 2, o.max_seconds = 0;
        optimize_patches(s.mesh, index, o);
    });
    run([](Setup& s, const SurfaceIndex& index) {
        MeanAscentOptions o;
        o.locked = s.locked, o.slide = &s.slide, o.threads = 2, o.max_seconds = 0;
        raise_mean(s.mesh, index, o);
    });
    CHECK(gain > 0.05);  // the min-raising passes moved the nodes
}
