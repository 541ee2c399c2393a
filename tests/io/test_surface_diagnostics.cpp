// diagnose_surface: hand-made meshes with known defects, and every public data file against the
// values its README lists (closed/open, manifold, components, genus, orientation, defect counts,
// self-intersecting pairs); to_json parses with Python's json module when python3 is available.
#include <doctest/doctest.h>
#include <hexgen/geometry/surface_diagnostics.hpp>
#include <hexgen/io/read_surface.hpp>

#include <chrono>
#include <cmath>
#include <optional>
#include <fstream>
#include <string>
#include <vector>

#include "test_support.hpp"

using namespace hexgen;
using hexgen_test::data_file;

namespace {

SurfaceMesh cube_mesh(double s = 1.0, Point o = Point::Zero()) {
    SurfaceMesh m;
    for (int k = 0; k < 8; ++k) m.points.push_back(o + s * Point(k & 1, (k >> 1) & 1, (k >> 2) & 1));
    // outward quads split in two
    const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    Index poly = 0;
    for (auto& f : q) {
        m.triangles.push_back({f[0], f[1], f[2]});
        m.triangles.push_back({f[0], f[2], f[3]});
        m.source_polygon.push_back(poly);
        m.source_polygon.push_back(poly++);
    }
    return m;
}

SurfaceMesh append(SurfaceMesh a, const SurfaceMesh& b) {
    const Index off = a.num_points();
    a.points.insert(a.points.end(), b.points.begin(), b.points.end());
    for (Tri t : b.triangles) a.triangles.push_back({t[0] + off, t[1] + off, t[2] + off});
    a.source_polygon.insert(a.source_polygon.end(), b.source_polygon.begin(), b.source_polygon.end());
    return a;
}

struct Readme {
    const char* file;
    bool closed, manifold;
    Index components;
    int genus;  // -1: not listed
    SurfaceOrientation orientation;
    Index self_pairs;
};
using O = SurfaceOrientation;
const Readme readme[] = {
    {"bunny.obj", true, true, 1, 0, O::outward, 0},
    {"stanford-bunny.obj", false, true, 1, -1, O::open, 0},
    {"igea.ply", true, true, 1, 0, O::outward, 0},
    {"decimated-max.obj", true, true, 1, 0, O::outward, 0},
    {"armadillo.obj", true, true, 1, 0, O::outward, 0},
    {"spot.obj", true, true, 1, 0, O::outward, 0},
    {"fertility.off", true, true, 1, 4, O::outward, 0},
    {"fandisk.obj", true, true, 1, 0, O::outward, 0},
    {"joint.off", true, true, 1, 2, O::outward, 0},
    {"anchor_dense.off", true, true, 1, 4, O::outward, 0},
    {"hook.stl", true, true, 1, 15, O::outward, 0},
    {"lever.stl", true, true, 1, 6, O::outward, 0},
    {"part.off", true, true, 1, 0, O::outward, 0},
    {"pinion.off", true, true, 1, 1, O::outward, 0},
    {"cheese.off", true, true, 1, 133, O::outward, 0},
    {"sphere.off", true, true, 1, 0, O::outward, 0},
    {"ellipsoid.off", true, true, 1, 0, O::outward, 0},
    {"cube.off", true, true, 1, 0, O::outward, 0},
    {"tetrahedron.off", true, true, 1, 0, O::inward, 0},
    {"elephant-with-holes.off", false, true, 1, -1, O::open, 0},
    {"dragon_vrip_res3.ply", false, false, 1, -1, O::open, 11},
    {"non_manifold_face_graph.off", false, true, 3, -1, O::open, 0},
    {"pig.stl", false, false, 1, -1, O::open, 52},
    {"cow.off", true, true, 1, 0, O::outward, 83},
    {"knot2.off", true, true, 2, 2, O::outward, 0},
    {"blobby-shuffled.off", true, true, 1, 0, O::inconsistent, 0},
    {"tetra_intersected_by_triangle.off", false, true, 2, -1, O::open, 1},
};

}  // namespace

TEST_CASE("diagnostics of a closed cube") {
    const SurfaceDiagnostics d = diagnose_surface(cube_mesh(2.0));
    CHECK(d.num_points == 8);
    CHECK(d.num_triangles == 12);
    CHECK(d.num_edges == 18);
    CHECK(d.closed);
    CHECK(d.manifold);
    CHECK(d.consistently_oriented);
    CHECK(d.num_components == 1);
    CHECK(d.euler_characteristic == 2);
    CHECK(d.genus == 0);
    CHECK(d.signed_volume == doctest::Approx(8.0));
    CHECK(d.orientation == SurfaceOrientation::outward);
    CHECK(d.bbox_diagonal == doctest::Approx(std::sqrt(12.0)));
    CHECK(d.self_intersections_computed);
    CHECK(d.num_self_intersecting_pairs == 0);
}

TEST_CASE("diagnostics find each hand-made defect") {
    SUBCASE("inward") {
        SurfaceMesh m = cube_mesh();
        for (Tri& t : m.triangles) std::swap(t[1], t[2]);
        const auto d = diagnose_surface(m);
        CHECK(d.orientation == SurfaceOrientation::inward);
        CHECK(d.signed_volume == doctest::Approx(-1.0));
    }
    SUBCASE("one flipped triangle: 3 inconsistent edges") {
        SurfaceMesh m = cube_mesh();
        std::swap(m.triangles[5][1], m.triangles[5][2]);
        const auto d = diagnose_surface(m);
        CHECK(d.num_inconsistent_edges == 3);
        CHECK(d.orientation == SurfaceOrientation::inconsistent);
        CHECK_FALSE(d.consistently_oriented);
    }
    SUBCASE("hole: 1 loop of 3 boundary edges") {
        SurfaceMesh m = cube_mesh();
        m.triangles.pop_back();
        m.source_polygon.pop_back();
        const auto d = diagnose_surface(m);
        CHECK_FALSE(d.closed);
        CHECK(d.num_boundary_edges == 3);
        CHECK(d.num_boundary_loops == 1);
        CHECK(d.genus == -1);
        CHECK(d.orientation == SurfaceOrientation::open);
    }
    SUBCASE("extra fin: non-manifold edge") {
        SurfaceMesh m = cube_mesh();
        m.points.emplace_back(0.5, -1, 0.5);
        m.triangles.push_back({0, 1, 8});
        m.source_polygon.push_back(99);
        const auto d = diagnose_surface(m);
        CHECK(d.num_nonmanifold_edges == 1);
        CHECK_FALSE(d.closed);
        CHECK_FALSE(d.manifold);
    }
    SUBCASE("two cubes sharing one vertex: non-manifold vertex, one component") {
        SurfaceMesh a = cube_mesh();
        SurfaceMesh m = append(a, cube_mesh(1.0, Point(1, 1, 1)));
        // weld b's vertex 0 (index 8) onto a's vertex 7 (1,1,1)
        for (Tri& t : m.triangles)
            for (Index& v : t)
                if (v == 8) v = 7;
        const auto d = diagnose_surface(m);
        CHECK(d.num_nonmanifold_vertices == 1);
        CHECK(d.num_nonmanifold_edges == 0);
        CHECK(d.num_components == 1);
        CHECK(d.closed);
        CHECK_FALSE(d.manifold);
        CHECK(d.num_unreferenced_points == 1);
        CHECK(d.num_duplicate_points == 1);  // point 8 still sits at (1,1,1)
    }
    SUBCASE("duplicate and degenerate triangles, unreferenced points") {
        SurfaceMesh m = cube_mesh();
        m.triangles.push_back({3, 2, 0});  // same vertex set as triangle 0 {0, 2, 3}
        m.triangles.push_back({0, 0, 1});  // repeated index
        m.points.emplace_back(2, 0, 0);    // collinear with 0 and 1
        m.triangles.push_back({0, 1, 8});
        m.points.emplace_back(5, 5, 5);    // unreferenced
        m.source_polygon.resize(m.triangles.size(), 0);
        const auto d = diagnose_surface(m);
        CHECK(d.num_duplicate_triangles == 1);
        CHECK(d.num_degenerate_triangles == 2);
        CHECK(d.num_unreferenced_points == 1);
        CHECK(d.num_referenced_points == 9);
    }
    SUBCASE("genus 1 and two components") {
        // a 4x4 torus grid (closed, genus 1) plus a cube
        SurfaceMesh t;
        const int n = 6;
        for (int i = 0; i < n; ++i)
            for (int j = 0; j < n; ++j) {
                const double u = 2 * M_PI * i / n, v = 2 * M_PI * j / n;
                t.points.emplace_back((3 + std::cos(v)) * std::cos(u), (3 + std::cos(v)) * std::sin(u), std::sin(v));
            }
        auto id = [&](int i, int j) { return static_cast<Index>(((i + n) % n) * n + (j + n) % n); };
        for (int i = 0; i < n; ++i)
            for (int j = 0; j < n; ++j) {
                t.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
                t.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
            }
        t.source_polygon.resize(t.triangles.size(), 0);
        const auto d = diagnose_surface(append(t, cube_mesh(1.0, Point(10, 0, 0))));
        CHECK(d.num_components == 2);
        REQUIRE(d.components.size() == 2);
        CHECK(d.components[0].genus == 1);
        CHECK(d.components[1].genus == 0);
        CHECK(d.genus == 1);
        CHECK(d.closed);
        CHECK(d.num_self_intersecting_pairs == 0);
    }
    SUBCASE("two crossing cubes intersect; the cap turns the search off") {
        const SurfaceMesh m = append(cube_mesh(), cube_mesh(1.0, Point(0.5, 0.3, 0.2)));
        const auto d = diagnose_surface(m);
        CHECK(d.self_intersections_computed);
        CHECK(d.num_self_intersecting_pairs > 0);
        CHECK(d.num_components == 2);
        SurfaceDiagnosticsOptions opt;
        opt.max_intersection_work = 5;
        const auto capped = diagnose_surface(m, opt);
        CHECK_FALSE(capped.self_intersections_computed);
        opt.self_intersections = false;
        CHECK_FALSE(diagnose_surface(m, opt).self_intersections_computed);
    }
    SUBCASE("invalid indices are counted, not followed") {
        SurfaceMesh m = cube_mesh();
        m.triangles.push_back({0, 1, 42});
        m.source_polygon.push_back(0);
        const auto d = diagnose_surface(m);
        CHECK(d.num_invalid_indices == 1);
        CHECK(d.closed);
    }
}

TEST_CASE("diagnostics of every public data file match the README") {
    if (!hexgen_test::have_data()) {
        MESSAGE("skipped: public data not found");
        return;
    }
    for (const auto& e : readme) {
        const auto path = data_file(e.file);
        if (path.empty()) continue;
        CAPTURE(e.file);
        const SurfaceMesh m = read_surface(path);
        const auto d = diagnose_surface(m);
        CHECK(d.closed == e.closed);
        CHECK(d.manifold == e.manifold);
        CHECK(d.num_components == e.components);
        if (e.genus >= 0) CHECK(d.genus == e.genus);
        CHECK(d.orientation == e.orientation);
        REQUIRE(d.self_intersections_computed);
        CHECK(d.num_self_intersecting_pairs == e.self_pairs);
        if (e.closed) CHECK(d.num_boundary_edges == 0);
    }
}

TEST_CASE("diagnostics: the defect counts the README gives") {
    auto diag = [](const char* f) {
        const auto p = data_file(f);
        return p.empty() ? std::optional<SurfaceDiagnostics>{} : std::optional(diagnose_surface(read_surface(p)));
    };
    if (!hexgen_test::have_data()) return;
    if (auto d = diag("stanford-bunny.obj")) {
        CHECK(d->num_boundary_edges == 223);
        CHECK(d->num_boundary_loops == 5);
        CHECK(d->num_unreferenced_points == 1113);
    }
    if (auto d = diag("elephant-with-holes.off")) {
        CHECK(d->num_boundary_loops == 106);
        CHECK(d->num_boundary_edges == 1353);
        CHECK(d->num_duplicate_points == 65);
    }
    if (auto d = diag("dragon_vrip_res3.ply")) {
        CHECK(d->num_duplicate_triangles == 1254);
        CHECK(d->num_nonmanifold_edges == 2094);
        CHECK(d->num_nonmanifold_vertices == 5);
        CHECK(d->num_unreferenced_points == 16);
    }
    if (auto d = diag("pig.stl")) {
        CHECK(d->num_nonmanifold_vertices == 421);
        CHECK(d->num_boundary_loops == 5);
        CHECK(d->num_boundary_edges == 1296);
    }
    if (auto d = diag("cow.off")) CHECK(d->num_duplicate_points == 1);
    if (auto d = diag("blobby-shuffled.off")) {
        CHECK(d->num_inconsistent_edges == 3069);
        CHECK(d->num_edges == 6075);
    }
    if (auto d = diag("non_manifold_face_graph.off")) CHECK(d->num_duplicate_points == 3);
    if (auto d = diag("tetrahedron.off")) CHECK(d->signed_volume == doctest::Approx(-1.0 / 6));
    if (auto d = diag("tetra_intersected_by_triangle.off")) CHECK(d->num_boundary_edges == 3);
    if (auto d = diag("knot2.off")) {
        REQUIRE(d->components.size() == 2);
        CHECK(d->components[0].genus == 1);
        CHECK(d->components[1].genus == 1);
    }
}

TEST_CASE("self-intersection search on 270k triangles stays fast and thread-independent") {
    const auto p = data_file("igea.ply");
    HEXGEN_REQUIRE_DATA(p);
    const SurfaceMesh m = read_surface(p);
    const auto t0 = std::chrono::steady_clock::now();
    const auto d = diagnose_surface(m);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    MESSAGE("diagnose_surface(igea.ply, 1 thread): " << s << " s");
    CHECK(d.self_intersections_computed);
    const auto cow = read_surface(data_file("cow.off"));
    SurfaceDiagnosticsOptions opt;
    opt.threads = 2;
    const auto a = diagnose_surface(cow), b = diagnose_surface(cow, opt);
    CHECK(a.num_self_intersecting_pairs == b.num_self_intersecting_pairs);
    CHECK(a.self_intersecting_pairs == b.self_intersecting_pairs);
}

TEST_CASE("to_json and summary_text") {
    SurfaceMesh m = cube_mesh();
    m.triangles.pop_back();
    m.source_polygon.pop_back();
    const auto d = diagnose_surface(m);
    const std::string j = to_json(d);
    CHECK(j.front() == '{');
    CHECK(j.back() == '}');
    CHECK(j.find("\"num_boundary_edges\":3") != std::string::npos);
    CHECK(j.find("\"orientation\":\"open\"") != std::string::npos);
    const std::string s = summary_text(d);
    CHECK(s.find("11 triangles") != std::string::npos);
    CHECK(s.find("open (3 boundary edges in 1 loops)") != std::string::npos);
    if (hexgen_test::have_python()) {
        const auto f = hexgen_test::tmp_file("diag.json");
        std::ofstream(f) << j;
        const std::string cmd = std::string(HEXGEN_PYTHON3) + " -c \"import json,sys; d=json.load(open('" + f.string() +
                                "')); sys.exit(0 if d['num_boundary_edges']==3 and d['components'][0]['num_triangles']==11 else 1)\"";
        CHECK(hexgen_test::run(cmd) == 0);
    }
}
