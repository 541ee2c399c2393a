// Sharp corners and creases (tree/criteria_sharp.hpp): which vertices and edges are sampled, the convex /
// concave test, and the SharpHalo criterion's ball per level.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>

#include <hexgen/tree/criteria_sharp.hpp>

using namespace hexgen;

namespace {
/// The unit corner tetrahedron, outward (inward when `flip`).
SurfaceMesh tetrahedron(bool flip = false) {
    SurfaceMesh s;
    s.points = {Point(0, 0, 0), Point(1, 0, 0), Point(0, 1, 0), Point(0, 0, 1)};
    s.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
    if (flip)
        for (auto& t : s.triangles) std::swap(t[1], t[2]);
    return s;
}
/// The regular octahedron, outward: corner defects 2 pi / 3, normal angle between faces 70.5 degrees.
SurfaceMesh octahedron() {
    SurfaceMesh s;
    s.points = {Point(1, 0, 0), Point(-1, 0, 0), Point(0, 1, 0), Point(0, -1, 0), Point(0, 0, 1), Point(0, 0, -1)};
    s.triangles = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
    return s;
}
double distance_to_segment(const Point& q, const Point& a, const Point& b) {
    const double t = std::clamp((q - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
    return (a + t * (b - a) - q).norm();
}
}  // namespace

TEST_CASE("sharp_points: the tetrahedron's corners and creases, sampled along every edge") {
    const SurfaceMesh s = tetrahedron();
    SharpPointOptions o;
    o.spacing = 0.1;
    const auto pts = sharp_points(s, o);
    static constexpr int edges[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
    // every point lies on an edge
    for (const Point& p : pts) {
        double best = 1e300;
        for (const auto& e : edges) best = std::min(best, distance_to_segment(p, s.points[e[0]], s.points[e[1]]));
        CHECK(best < 1e-12);
    }
    // every edge is covered at the spacing, every corner is a point
    for (const auto& e : edges)
        for (int i = 0; i <= 20; ++i) {
            const Point q = s.points[e[0]] + (s.points[e[1]] - s.points[e[0]]) * (i / 20.0);
            double best = 1e300;
            for (const Point& p : pts) best = std::min(best, (p - q).norm());
            CHECK(best <= 0.5 * o.spacing + 1e-12);
        }
    // corners only: the four vertices (defects pi / 2 and 3.67 > 1.2)
    o.creases = false;
    const auto corners = sharp_points(s, o);
    CHECK(corners.size() == 4);
    o.corner_defect = 2.0;  // the right-angled corner at the origin (pi / 2) is no longer sharp
    CHECK(sharp_points(s, o).size() == 3);
    // creases only, at a threshold above the axis edges' 90 degrees: the three slanted edges (125 degrees)
    o.corners = false;
    o.creases = true;
    o.crease_angle = 100;
    for (const Point& p : sharp_points(s, o)) CHECK(std::abs(p.x() + p.y() + p.z() - 1) < 1e-12);
}

TEST_CASE("sharp_points: concave features only when asked, smooth-enough surfaces give none") {
    SharpPointOptions o;
    o.spacing = 0.25;
    const auto outward = sharp_points(tetrahedron(), o);
    o.concave = false;
    CHECK(sharp_points(tetrahedron(true), o).empty());  // inward: every feature is concave
    o.concave = true;
    CHECK(sharp_points(tetrahedron(true), o).size() == outward.size());
    // octahedron: six corners (defect 2.09), no crease at 80 degrees (70.5), all creases at 60
    SharpPointOptions oc;
    oc.spacing = 0.25;
    CHECK(sharp_points(octahedron(), oc).size() == 6);
    oc.crease_angle = 60;
    CHECK(sharp_points(octahedron(), oc).size() > 6);
    oc.corner_defect = 2.5;
    oc.creases = false;
    CHECK(sharp_points(octahedron(), oc).empty());
    // degenerate and open input: no crash, nothing through the bad vertices
    SurfaceMesh open = tetrahedron();
    open.triangles.pop_back();
    o.crease_angle = 80;
    for (const Point& p : sharp_points(open, o)) CHECK(p.norm() < 1e-12);
    CHECK(sharp_points(SurfaceMesh{}, o).empty());
}

TEST_CASE("SharpHalo: a ball of `radius` child edges per level, only in [from_level, level)") {
    const PointGrid grid({Point(0, 0, 0)}, 1.0);
    SharpHalo h{&grid, 3, 5, 4.0};
    CellView c;
    c.level = 3;
    c.size = 0.1;
    c.diagonal = 0.1 * std::sqrt(3.0);
    const double reach = 4.0 * 0.05 + 0.5 * c.diagonal;
    c.center = Point(reach - 1e-9, 0, 0);
    CHECK(h(c));
    c.center = Point(reach + 1e-9, 0, 0);
    CHECK_FALSE(h(c));
    c.center = Point(0.01, 0, 0);
    CHECK(h(c));
    c.level = 2;  // coarser than from_level: the other criteria's business
    CHECK_FALSE(h(c));
    c.level = 5;  // at the cap
    CHECK_FALSE(h(c));
    const PointGrid none;
    c.level = 3;
    CHECK_FALSE(SharpHalo{&none, 0, 10, 4.0}(c));
    CHECK_FALSE(SharpHalo{}(c));
}
