// Winding number (exact and fast) against ray parity, orientation repair, signed distance, bad input.
#include <doctest/doctest.h>

#include <random>

#include "hexgen/geometry/surface_index.hpp"
#include "model_loader.hpp"
#include "test_support.hpp"

using namespace hexgen;

namespace {

// Ray parity: number of triangles hit by the ray p + s d (s > 0), Moeller-Trumbore in double precision.
// Returns -1 when the ray passes within 1e-9 (relative) of an edge or a vertex, so the caller retries with
// another direction (the count there would not be reliable).
int ray_hits(const SurfaceMesh& s, const Point& p, const Vec3& d) {
    int hits = 0;
    for (const Tri& t : s.triangles) {
        const Point &a = s.points[t[0]], &b = s.points[t[1]], &c = s.points[t[2]];
        const Vec3 e1 = b - a, e2 = c - a;
        const Vec3 h = d.cross(e2);
        const double det = e1.dot(h);
        const double scale = e1.norm() * e2.norm();
        if (std::abs(det) <= 1e-12 * scale) continue;  // parallel (or degenerate)
        const double inv = 1.0 / det;
        const Vec3 q = p - a;
        const double u = q.dot(h) * inv;
        if (u < -1e-9 || u > 1 + 1e-9) continue;
        const Vec3 r = q.cross(e1);
        const double v = d.dot(r) * inv;
        if (v < -1e-9 || u + v > 1 + 1e-9) continue;
        const double tt = e2.dot(r) * inv;
        if (tt <= 0) continue;
        if (u < 1e-9 || v < 1e-9 || u + v > 1 - 1e-9) return -1;
        ++hits;
    }
    return hits;
}

Vec3 random_direction(std::mt19937_64& rng) {
    std::normal_distribution<double> N(0, 1);
    return Vec3(N(rng), N(rng), N(rng)).normalized();
}

/// Parity of one random ray that does not graze an edge (retries up to 20 directions).
int ray_parity(const SurfaceMesh& s, const Point& p, std::mt19937_64& rng) {
    for (int k = 0; k < 20; ++k) {
        const int h = ray_hits(s, p, random_direction(rng));
        if (h >= 0) return h % 2;
    }
    return -1;
}

SurfaceMesh unit_cube() {
    SurfaceMesh m;
    for (int i = 0; i < 8; ++i) m.points.emplace_back(i & 1, (i >> 1) & 1, (i >> 2) & 1);
    // outward quads (as vertex ids with x = bit 0, y = bit 1, z = bit 2), split into two triangles each
    const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& q : quads) {
        m.triangles.push_back({q[0], q[1], q[2]});
        m.triangles.push_back({q[0], q[2], q[3]});
    }
    for (Index t = 0; t < 12; ++t) m.source_polygon.push_back(t);
    return m;
}

double signed_volume(const SurfaceMesh& s) {
    double v = 0;
    for (const Tri& t : s.triangles) v += s.points[t[0]].dot(s.points[t[1]].cross(s.points[t[2]])) / 6.0;
    return v;
}

/// Each directed edge used at most once: consistently oriented (for a manifold surface).
bool consistently_oriented(const SurfaceMesh& s) {
    std::vector<std::pair<Index, Index>> e;
    for (const Tri& t : s.triangles)
        for (int k = 0; k < 3; ++k) e.emplace_back(t[k], t[(k + 1) % 3]);
    std::sort(e.begin(), e.end());
    return std::adjacent_find(e.begin(), e.end()) == e.end();
}

std::vector<Point> random_points_in_box(const Box& box, double grow, int n, std::mt19937_64& rng) {
    std::uniform_real_distribution<double> U(0, 1);
    const Vec3 e = box.hi - box.lo;
    std::vector<Point> pts;
    for (int i = 0; i < n; ++i)
        pts.push_back(box.lo - grow * e + Vec3(U(rng), U(rng), U(rng)).cwiseProduct((1 + 2 * grow) * e));
    return pts;
}

}  // namespace

TEST_CASE("winding number: 1 inside, 0 outside, equal to ray parity, on every closed model") {
    for (const char* name : hexgen_test::closed_models) {
        const auto path = hexgen_test::data_file(name);
        HEXGEN_REQUIRE_DATA(path);
        CAPTURE(std::string(name));
        const SurfaceIndex idx(hexgen_test::load_model(path.string()), SurfaceIndexOptions{.threads = 2});
        const SurfaceMesh& s = idx.surface();
        CHECK(idx.report().closed());
        CHECK(idx.report().orientation_conflicts == 0);
        const double diag = idx.diagonal();
        std::mt19937_64 rng(2024);
        const int n = std::clamp(static_cast<int>(5e6 / s.num_triangles()), 40, 400);
        const std::vector<Point> cand = random_points_in_box(idx.bounding_box(), 0.05, 4 * n, rng);
        int tested = 0, inside_count = 0, bad_exact = 0, bad_fast = 0;
        double max_fast_err = 0;
        for (const Point& p : cand) {
            if (tested == n) break;
            if (idx.unsigned_distance(p) <= 0.01 * diag) continue;
            const int parity = ray_parity(s, p, rng);
            REQUIRE(parity >= 0);
            ++tested;
            inside_count += parity;
            const double we = idx.winding_number_exact(p);
            const double wf = idx.winding_number(p);
            if (std::abs(we - parity) > 1e-6) ++bad_exact;
            if (idx.inside(p) != (parity == 1)) ++bad_fast;
            max_fast_err = std::max(max_fast_err, std::abs(wf - parity));
        }
        MESSAGE(name << ": " << tested << " points (" << inside_count << " inside), fast winding max error "
                     << max_fast_err);
        CHECK(tested == n);
        CHECK(bad_exact == 0);
        CHECK(bad_fast == 0);
        CHECK(max_fast_err < 0.1);  // beta = 2, second order: classification margin is 0.5
    }
}

TEST_CASE("inside/outside on open, self-intersecting, scrambled and non-manifold models") {
    // Reference for open inputs (elephant-with-holes, pig): 15 random-direction ray parities; a point is
    // "deep inside" when at least 13 are odd and it is farther than 2% of the diagonal from the surface.
    // For the closed ones (cow: self-intersecting, blobby: scrambled orientation) ray parity of the closed
    // body is exact (it does not depend on orientation); cow also uses the exact winding number.
    for (const char* name : {"elephant-with-holes.off", "cow.off", "blobby-shuffled.off", "pig.stl"}) {
        const auto path = hexgen_test::data_file(name);
        HEXGEN_REQUIRE_DATA(path);
        CAPTURE(std::string(name));
        const SurfaceMesh input = hexgen_test::load_model(path.string());
        const SurfaceIndex idx(input, SurfaceIndexOptions{.threads = 2});
        const double diag = idx.diagonal();
        const bool closed_input = std::string(name) == "cow.off" || std::string(name) == "blobby-shuffled.off";
        std::mt19937_64 rng(77);
        // the elephant is slim: more points to find enough deep inside ones
        const int wanted = std::string(name) == "elephant-with-holes.off" ? 1500 : 400;
        const std::vector<Point> cand = random_points_in_box(idx.bounding_box(), 0.0, 8 * wanted, rng);
        int deep_inside = 0, missed = 0, deep_outside = 0, outside_wrong = 0, tested = 0;
        for (const Point& p : cand) {
            if (tested == wanted) break;
            if (idx.unsigned_distance(p) <= 0.02 * diag) continue;
            ++tested;
            bool in = false, out = false;
            if (closed_input) {
                const int parity = ray_parity(input, p, rng);
                REQUIRE(parity >= 0);
                in = parity == 1;
                out = parity == 0;
                if (std::string(name) == "cow.off") {
                    const double we = idx.winding_number_exact(p);
                    CHECK(std::abs(we - std::round(we)) < 1e-6);  // closed: integer off the surface
                    in = in || we >= 0.5;
                    out = out && we < 0.5;
                }
            } else {
                int odd = 0, valid = 0;
                for (int k = 0; k < 15; ++k) {
                    const int h = ray_hits(input, p, random_direction(rng));
                    if (h < 0) continue;
                    ++valid;
                    odd += h % 2;
                }
                in = valid >= 13 && odd >= 13;
                out = valid >= 13 && odd <= 2;
            }
            if (in) {
                ++deep_inside;
                if (!idx.inside(p)) ++missed;
            }
            if (out) {
                ++deep_outside;
                if (idx.inside(p)) ++outside_wrong;
            }
        }
        MESSAGE(name << ": " << deep_inside << " deep inside, " << missed << " missed; " << deep_outside
                     << " outside, " << outside_wrong << " wrong");
        CHECK(deep_inside >= 20);
        CHECK(missed == 0);
        CHECK(outside_wrong == 0);
        // points outside the bounding box are outside
        std::uniform_real_distribution<double> U(0, 1);
        const Box b = idx.bounding_box();
        int wrong = 0;
        for (int i = 0; i < 500; ++i) {
            const Point c = b.center();
            const Point p = c + (0.5 + U(rng)) * diag * random_direction(rng);  // beyond the box (half diagonal)
            if (idx.inside(p)) ++wrong;
        }
        CHECK(wrong == 0);
    }
}

TEST_CASE("orientation repair on the public models") {
    {
        const auto path = hexgen_test::data_file("tetrahedron.off");
        HEXGEN_REQUIRE_DATA(path);
        const SurfaceMesh m = hexgen_test::load_model(path.string());
        const SurfaceIndex idx(m);
        CHECK(idx.report().components == 1);
        CHECK(idx.report().components_flipped == 1);
        CHECK(idx.report().triangles_flipped == 4);
        CHECK(signed_volume(idx.surface()) > 0);
        const Point c(0.25, 0.25, 0.25);
        CHECK(idx.winding_number(c) == doctest::Approx(1.0).epsilon(1e-9));
        CHECK(idx.inside(c));
        CHECK(idx.signed_distance(c) < 0);
        const SurfaceIndex raw(m, SurfaceIndexOptions{.repair_orientation = false});
        CHECK(raw.report().triangles_flipped == 0);
        CHECK_FALSE(raw.report().orientation_repaired);
        CHECK(raw.winding_number_exact(c) == doctest::Approx(-1.0).epsilon(1e-9));
        CHECK_FALSE(raw.inside(c));
    }
    {
        const auto path = hexgen_test::data_file("blobby-shuffled.off");
        HEXGEN_REQUIRE_DATA(path);
        const SurfaceMesh m = hexgen_test::load_model(path.string());
        CHECK_FALSE(consistently_oriented(m));
        const SurfaceIndex idx(m);
        const SurfaceReport& r = idx.report();
        MESSAGE("blobby: flipped " << r.triangles_flipped << " of " << r.triangles);
        CHECK(r.triangles_flipped > 1000);
        CHECK(r.components == 1);
        CHECK(r.closed_components == 1);
        CHECK(r.orientation_conflicts == 0);
        CHECK(r.closed());
        CHECK(consistently_oriented(idx.surface()));
        CHECK(signed_volume(idx.surface()) > 0);
        CHECK(static_cast<Index>(r.flipped_triangles.size()) == r.triangles_flipped);
        for (Index t : r.flipped_triangles) {
            const Tri& a = m.triangles[t];
            const Tri& b = idx.surface().triangles[t];
            CHECK((a[0] == b[0] && a[1] == b[2] && a[2] == b[1]));
        }
    }
    {
        const auto path = hexgen_test::data_file("knot2.off");
        HEXGEN_REQUIRE_DATA(path);
        const SurfaceIndex idx(hexgen_test::load_model(path.string()));
        CHECK(idx.report().components == 2);
        CHECK(idx.report().closed_components == 2);
        CHECK(idx.report().triangles_flipped == 0);
    }
    {
        const auto path = hexgen_test::data_file("elephant-with-holes.off");
        HEXGEN_REQUIRE_DATA(path);
        const SurfaceIndex idx(hexgen_test::load_model(path.string()));
        CHECK(idx.report().boundary_edges == 1353);
        CHECK_FALSE(idx.report().closed());
        CHECK(idx.report().triangles_flipped == 0);  // already outward
    }
    {
        const auto path = hexgen_test::data_file("dragon_vrip_res3.ply");
        HEXGEN_REQUIRE_DATA(path);
        const SurfaceIndex idx(hexgen_test::load_model(path.string()));
        MESSAGE("dragon: duplicates " << idx.report().duplicate_triangles << ", non-manifold edges "
                                      << idx.report().non_manifold_edges << ", components " << idx.report().components);
        CHECK(idx.report().duplicate_triangles == 1254);
        CHECK(idx.report().used_triangles == idx.report().triangles - 1254 - idx.report().degenerate_triangles);
    }
}

TEST_CASE("orientation repair on synthetic surfaces") {
    std::mt19937_64 rng(5);
    // a cube with random flipped triangles, and an inward cube
    for (int trial = 0; trial < 20; ++trial) {
        SurfaceMesh m = unit_cube();
        Index flips = 0;
        for (Tri& t : m.triangles)
            if (rng() % 2) {
                std::swap(t[1], t[2]);
                ++flips;
            }
        const SurfaceIndex idx(m);
        CHECK(idx.surface().triangles == unit_cube().triangles);
        CHECK(idx.report().triangles_flipped == flips);
        CHECK(idx.report().closed());
        CHECK(idx.winding_number(Point(0.5, 0.5, 0.5)) == doctest::Approx(1.0));
    }
    // an open box (top removed), inward: made outward by the winding-number rule
    {
        SurfaceMesh m = unit_cube();
        m.triangles.erase(m.triangles.begin() + 2, m.triangles.begin() + 4);  // remove the z = 1 face
        m.source_polygon.resize(10);
        for (Tri& t : m.triangles) std::swap(t[1], t[2]);
        const SurfaceIndex idx(m);
        CHECK(idx.report().boundary_edges == 4);
        CHECK(idx.report().closed_components == 0);
        CHECK(idx.report().components_flipped == 1);
        CHECK(idx.report().triangles_flipped == 10);
        CHECK(idx.triangle_normal(0).dot(Vec3(0, 0, -1)) == doctest::Approx(1.0));  // bottom faces down
        CHECK(idx.inside(Point(0.5, 0.5, 0.3)));
    }
    // degenerate and duplicate triangles are skipped and reported
    {
        SurfaceMesh m = unit_cube();
        m.points.emplace_back(0.5, 0, 0);                       // on edge (0,1): a zero-area triangle
        m.triangles.push_back({0, 1, 8});
        m.triangles.push_back({m.triangles[3][0], m.triangles[3][2], m.triangles[3][1]});  // duplicate, flipped
        m.triangles.push_back({2, 2, 5});                       // repeated vertex
        const SurfaceIndex idx(m);
        CHECK(idx.report().degenerate_triangles == 2);
        CHECK(idx.report().duplicate_triangles == 1);
        CHECK(idx.report().used_triangles == 12);
        CHECK(idx.report().closed());
        CHECK_FALSE(idx.uses_triangle(12));
        CHECK_FALSE(idx.uses_triangle(13));
        CHECK(idx.triangle_normal(12) == Vec3::Zero());
        CHECK(idx.winding_number(Point(0.5, 0.5, 0.5)) == doctest::Approx(1.0));
        CHECK(idx.closest_point(Point(0.5, -1, 0)).distance == doctest::Approx(1.0));
    }
}

TEST_CASE("orientation repair keeps the input majority on small open patches") {
    const auto path = hexgen_test::data_file("sphere.off");
    HEXGEN_REQUIRE_DATA(path);
    const SurfaceMesh sphere = hexgen_test::load_model(path.string());
    // a cap of the sphere (an open patch whose own winding number says little), inward, with 3 triangles
    // flipped against the others: the fill makes it consistent, the area majority keeps it inward
    SurfaceMesh cap;
    cap.points = sphere.points;
    for (const Tri& t : sphere.triangles) {
        const Point c = (sphere.points[t[0]] + sphere.points[t[1]] + sphere.points[t[2]]) / 3.0;
        if (c.z() > 0.35) cap.triangles.push_back({t[0], t[2], t[1]});
    }
    REQUIRE(cap.triangles.size() > 20);
    cap.source_polygon.resize(cap.triangles.size());
    SurfaceMesh mixed = cap;
    for (int k : {0, 5, 9}) std::swap(mixed.triangles[k][1], mixed.triangles[k][2]);
    const SurfaceIndex idx(mixed);
    CHECK(idx.report().components == 1);
    CHECK(idx.report().closed_components == 0);
    CHECK(idx.report().triangles_flipped == 3);
    CHECK(idx.surface().triangles == cap.triangles);
}

TEST_CASE("signed distance and its gradient") {
    const SurfaceIndex idx(unit_cube());
    CHECK(idx.signed_distance(Point(0.5, 0.5, 0.5)) == doctest::Approx(-0.5));
    CHECK(idx.signed_distance(Point(0.5, 0.5, 1.25)) == doctest::Approx(0.25));
    CHECK(idx.signed_distance(Point(2, 2, 2)) == doctest::Approx(std::sqrt(3.0)));
    Vec3 g;
    CHECK(idx.signed_distance(Point(0.5, 0.5, 0.9), g) == doctest::Approx(-0.1));
    CHECK(g.isApprox(Vec3(0, 0, 1)));
    CHECK(idx.signed_distance(Point(0.5, 0.5, 1.0), g) == 0.0);  // on the surface: the outward normal
    CHECK(g.isApprox(Vec3(0, 0, 1)));

    // gradient = finite differences of the signed distance, on a curved model
    const auto path = hexgen_test::data_file("bunny.obj");
    HEXGEN_REQUIRE_DATA(path);
    const SurfaceIndex b(hexgen_test::load_model(path.string()));
    std::mt19937_64 rng(3);
    const std::vector<Point> pts = random_points_in_box(b.bounding_box(), 0.1, 6000, rng);
    const double h = 1e-6 * b.diagonal();
    int checked = 0, bad = 0;
    for (std::size_t i = 0; i < 300; ++i) {
        const Point& p = pts[i];
        Vec3 grad;
        const double sd = b.signed_distance(p, grad);
        if (std::abs(sd) < 1e-3 * b.diagonal()) continue;
        CHECK(grad.norm() == doctest::Approx(1.0));
        Vec3 fd;
        for (int k = 0; k < 3; ++k) {
            Point a = p, c = p;
            a[k] -= h;
            c[k] += h;
            fd[k] = (b.signed_distance(c) - b.signed_distance(a)) / (2 * h);
        }
        ++checked;
        if ((fd - grad).norm() > 1e-3) ++bad;  // the medial axis (non-differentiable) is rarely hit
    }
    CHECK(checked > 200);
    CHECK(bad <= 2);
    // batch = single calls, independent of the thread count (> 4096 points: Morton-ordered path)
    std::vector<double> one(pts.size()), two(pts.size());
    b.signed_distances(pts, one, 1);
    b.signed_distances(pts, two, 2);
    std::vector<ClosestPoint> c1(pts.size()), c2(pts.size());
    b.closest_points(pts, c1, 1);
    b.closest_points(pts, c2, 2);
    std::vector<double> w(pts.size());
    b.winding_numbers(pts, w, 2);
    int diff = 0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
        if (one[i] != two[i] || one[i] != b.signed_distance(pts[i])) ++diff;
        const ClosestPoint s = b.closest_point(pts[i]);
        if (c1[i].triangle != c2[i].triangle || c1[i].triangle != s.triangle || c1[i].distance != s.distance ||
            c1[i].feature != s.feature)
            ++diff;
        if (w[i] != b.winding_number(pts[i])) ++diff;
    }
    CHECK(diff == 0);
    CHECK(b.nearest_vertex(b.surface().points[17]) == 17);
}

TEST_CASE("bad input throws hexgen::Error") {
    SurfaceMesh empty;
    CHECK_THROWS_AS(SurfaceIndex{empty}, Error);
    SurfaceMesh flat;
    flat.points = {Point(0, 0, 0), Point(1, 0, 0), Point(2, 0, 0)};
    flat.triangles = {{0, 1, 2}, {0, 0, 1}};
    CHECK_THROWS_AS(SurfaceIndex{flat}, Error);
    SurfaceMesh nan = unit_cube();
    nan.points[3][1] = std::numeric_limits<double>::quiet_NaN();
    try {
        SurfaceIndex idx(nan);
        FAIL("no error");
    } catch (const Error& e) {
        CHECK(e.where().element == 3);
    }
    SurfaceMesh inf = unit_cube();
    inf.points[0][0] = std::numeric_limits<double>::infinity();
    CHECK_THROWS_AS(SurfaceIndex{inf}, Error);
    SurfaceMesh bad = unit_cube();
    bad.triangles[5][2] = 8;
    try {
        SurfaceIndex idx(bad);
        FAIL("no error");
    } catch (const Error& e) {
        CHECK(e.where().element == 5);
    }
    const SurfaceIndex ok(unit_cube());
    CHECK_THROWS_AS(ok.triangle_normal(12), Error);
    CHECK_THROWS_AS(ok.uses_triangle(-1), Error);
}
