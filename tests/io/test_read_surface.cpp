// Surface readers: every public data file reads with the README's counts; format variants
// (OBJ corner forms, negative indices, continuation, CRLF; OFF headers and comments; PLY ascii /
// big-endian / little-endian with odd property layouts, tristrips; ASCII and binary STL) and
// write_surface round trips.
#include <doctest/doctest.h>
#include <hexgen/core/error.hpp>
#include <hexgen/io/read_surface.hpp>
#include <hexgen/io/write_surface.hpp>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "test_support.hpp"

using namespace hexgen;
using hexgen_test::data_file;
using hexgen_test::tmp_file;

namespace {

struct Expected {
    const char* file;
    Index triangles;
    Index referenced_vertices;
};
// From ../shared/data/README.md (vertices = referenced vertices; STL welded by exact coordinates).
const Expected expected_counts[] = {
    {"bunny.obj", 3674, 1839},          {"stanford-bunny.obj", 69451, 34834},
    {"igea.ply", 268686, 134345},       {"decimated-max.obj", 10540, 5272},
    {"armadillo.obj", 86482, 43243},    {"spot.obj", 5856, 2930},
    {"fertility.off", 9000, 4494},      {"fandisk.obj", 12946, 6475},
    {"joint.off", 446, 221},            {"anchor_dense.off", 7598, 3793},
    {"hook.stl", 7588, 3766},           {"lever.stl", 774, 377},
    {"part.off", 346, 175},             {"pinion.off", 1300, 650},
    {"cheese.off", 17786, 8629},        {"sphere.off", 320, 162},
    {"ellipsoid.off", 320, 162},        {"cube.off", 12, 8},
    {"tetrahedron.off", 4, 4},          {"elephant-with-holes.off", 4463, 2798},
    {"dragon_vrip_res3.ply", 47794, 22982}, {"non_manifold_face_graph.off", 21, 24},
    {"pig.stl", 16848, 8642},           {"cow.off", 5804, 2904},
    {"knot2.off", 11520, 5760},         {"blobby-shuffled.off", 4050, 2027},
    {"tetra_intersected_by_triangle.off", 5, 7},
};

Index referenced(const SurfaceMesh& m) {
    std::vector<char> used(m.points.size(), 0);
    for (const Tri& t : m.triangles)
        for (Index v : t) used.at(static_cast<std::size_t>(v)) = 1;
    return static_cast<Index>(std::count(used.begin(), used.end(), 1));
}

void check_valid(const SurfaceMesh& m) {
    REQUIRE(m.source_polygon.size() == m.triangles.size());
    bool ok = true;
    for (const Tri& t : m.triangles)
        for (Index v : t) ok &= (v >= 0 && v < m.num_points());
    CHECK(ok);
    bool finite = true;
    for (const Point& p : m.points) finite &= p.allFinite();
    CHECK(finite);
}

std::string write_bytes(const std::string& name, std::string_view bytes) {
    const auto p = tmp_file(name);
    std::ofstream(p, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    return p.string();
}

}  // namespace

TEST_CASE("every public data file reads with the README counts") {
    if (!hexgen_test::have_data()) {
        MESSAGE("skipped: public data not found");
        return;
    }
    for (const auto& e : expected_counts) {
        const auto path = data_file(e.file);
        if (path.empty()) continue;
        CAPTURE(e.file);
        const SurfaceMesh m = read_surface(path);
        check_valid(m);
        CHECK(m.num_triangles() == e.triangles);
        CHECK(referenced(m) == e.referenced_vertices);
    }
}

TEST_CASE("data files: unreferenced vertices, polygons and bounding boxes as in the README") {
    const auto sb = data_file("stanford-bunny.obj");
    HEXGEN_REQUIRE_DATA(sb);
    CHECK(read_surface(sb).num_points() == 34834 + 1113);
    const auto dragon = data_file("dragon_vrip_res3.ply");
    if (!dragon.empty()) CHECK(read_surface(dragon).num_points() == 22982 + 16);
    // 1 triangle + 10 quads: the fan split keeps the polygon ids
    const auto nm = data_file("non_manifold_face_graph.off");
    if (!nm.empty()) {
        const SurfaceMesh m = read_surface(nm);
        CHECK(m.source_polygon.front() == 0);
        CHECK(m.source_polygon.back() == 10);
        CHECK(std::set<Index>(m.source_polygon.begin(), m.source_polygon.end()).size() == 11);
    }
    const auto arm = data_file("armadillo.obj");
    if (!arm.empty()) {
        const Box b = read_surface(arm).bounding_box();
        CHECK(b.lo.x() == doctest::Approx(-0.4353).epsilon(1e-3));
        CHECK(b.hi.z() == doctest::Approx(0.3833).epsilon(1e-3));
    }
    const auto lever = data_file("lever.stl");
    if (!lever.empty()) {
        const Box b = read_surface(lever).bounding_box();
        CHECK(b.lo.x() == doctest::Approx(-163.1).epsilon(1e-3));
        CHECK(b.hi.z() == doctest::Approx(42.32).epsilon(1e-3));
    }
}

TEST_CASE("OBJ: corner forms, negative indices, comments, CRLF, continuation, polygons") {
    const std::string obj =
        "# a square and a triangle\r\n"
        "mtllib x.mtl\r\n"
        "o square\r\n"
        "v 0 0 0\r\n"
        "v 1 0 0 1.0\r\n"
        "v +1 1 0 0.5 0.5 0.5\r\n"
        "v 0 1e0 0\r\n"
        "vt 0 0\r\nvn 0 0 1\r\n"
        "g g1\r\ns off\r\nusemtl m\r\n"
        "f 1/1/1 2/1/1 3//1 4/1 # quad\r\n"
        "v 0.5 0.5 1\r\n"
        "f -1 \\\r\n -5 -4\r\n"
        "l 1 2\r\n";
    const SurfaceMesh m = read_surface_from_memory(obj, "obj", "t.obj");
    REQUIRE(m.num_points() == 5);
    REQUIRE(m.num_triangles() == 3);
    CHECK(m.triangles[0] == Tri{0, 1, 2});
    CHECK(m.triangles[1] == Tri{0, 2, 3});
    CHECK(m.triangles[2] == Tri{4, 0, 1});
    CHECK(m.source_polygon == std::vector<Index>{0, 0, 1});
    CHECK(m.points[2] == Point(1, 1, 0));
}

TEST_CASE("OFF: comments anywhere, header variants, face colours, polygons") {
    const std::string off =
        "# leading comment\n\n"
        "COFF # keyword comment\n"
        "# between header and counts\n"
        "5 2 0\n"
        "0 0 0 255 0 0 255\n"
        "1 0 0 255 0 0 255\n"
        "# comment inside the vertex block\n"
        "1 1 0 255 0 0 255\n"
        "0 1 0 255 0 0 255\n"
        "0.5 0.5 1 255 0 0 255\n"
        "4 0 1 2 3 0.1 0.2 0.3\n"
        "3 0 1 4\n";
    const SurfaceMesh m = read_surface_from_memory(off, "off", "t.off");
    CHECK(m.num_points() == 5);
    REQUIRE(m.num_triangles() == 3);
    CHECK(m.triangles[1] == Tri{0, 2, 3});
    CHECK(m.source_polygon == std::vector<Index>{0, 0, 1});
    // counts on the keyword line, NOFF with normals, 4OFF homogeneous
    CHECK(read_surface_from_memory("OFF 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "off").num_triangles() == 1);
    CHECK(read_surface_from_memory("NOFF\n3 1\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n", "off").num_points() == 3);
    const SurfaceMesh h = read_surface_from_memory("4OFF\n3 1 0\n0 0 0 1\n2 0 0 2\n0 3 0 3\n3 0 1 2\n", "off");
    CHECK(h.points[1] == Point(1, 0, 0));
    CHECK(h.points[2] == Point(0, 1, 0));
}

TEST_CASE("STL: ascii is read and welded, even when the binary size rule is not met") {
    const std::string stl =
        "solid two\n"
        "  facet normal 0 0 1\n    outer loop\n      vertex 0 0 0\n      vertex 1 0 0\n      vertex 1 1 0\n"
        "    endloop\n  endfacet\n"
        "  facet normal 0 0 1\n    outer loop\n      vertex 0 0 0\n      vertex 1 1 0\n      vertex -0 1 0\n"
        "    endloop\n  endfacet\n"
        "endsolid two\n";
    const SurfaceMesh m = read_surface_from_memory(stl, "stl", "t.stl");
    CHECK(m.num_points() == 4);
    CHECK(m.num_triangles() == 2);
    CHECK(m.triangles[1] == Tri{0, 2, 3});
}

TEST_CASE("STL: binary starting with 'solid' is binary by the size rule") {
    std::string b(84, '\0');
    std::memcpy(b.data(), "solid but binary", 16);
    const std::uint32_t n = 2;
    std::memcpy(b.data() + 80, &n, 4);
    auto put = [&](float x) { b.append(reinterpret_cast<const char*>(&x), 4); };
    const float tris[2][3][3] = {{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{1, 0, 0}, {1, 1, 0}, {0, 1, 0}}};
    for (auto& t : tris) {
        put(0), put(0), put(1);
        for (auto& v : t) put(v[0]), put(v[1]), put(v[2]);
        b.append(2, '\0');
    }
    const SurfaceMesh m = read_surface_from_memory(b, "stl", "b.stl");
    CHECK(m.num_triangles() == 2);
    CHECK(m.num_points() == 4);
    CHECK(m.triangles[1] == Tri{1, 3, 2});
}

TEST_CASE("PLY: ascii with extra properties, vertex_index, unknown elements with lists, tristrips") {
    const std::string ply =
        "ply\nformat ascii 1.0\ncomment made by hand\nobj_info nothing\n"
        "element camera 1\nproperty float view\nproperty list uchar int junk\n"
        "element vertex 4\nproperty uchar red\nproperty double z\nproperty float x\nproperty list int float nn\n"
        "property int16 y\n"
        "element face 1\nproperty uint8 flags\nproperty list uint32 int64 vertex_index\n"
        "element tristrips 1\nproperty list int int vertex_indices\n"
        "end_header\n"
        "1.5 3 7 8 9\n"
        "255 0 0 2 0.1 0.2 0\n"
        "255 0 1 0 0\n"
        "255 0 1 1 5 5\n"
        "255 1 0 0 1\n"
        "0 3 0 1 2\n"
        "6 0 1 2 -1 1 3\n";
    const SurfaceMesh m = read_surface_from_memory(ply, "ply", "t.ply");
    REQUIRE(m.num_points() == 4);
    CHECK(m.points[2] == Point(1, 5, 0));  // z, x, list, y order
    CHECK(m.points[3] == Point(0, 1, 1));
    REQUIRE(m.num_triangles() == 2);  // face + one strip triangle (the 2-vertex strip piece yields none)
    CHECK(m.triangles[0] == Tri{0, 1, 2});
    CHECK(m.triangles[1] == Tri{0, 1, 2});
    CHECK(m.source_polygon == std::vector<Index>{0, 1});
}

TEST_CASE("PLY: tristrip orientation alternates and drops degenerate triangles") {
    const std::string ply =
        "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\nproperty float z\n"
        "element tristrips 1\nproperty list int int vertex_indices\nend_header\n"
        "0 0 0\n1 0 0\n0 1 0\n1 1 0\n2 1 0\n"
        "7 0 1 2 3 3 3 4\n";
    const SurfaceMesh m = read_surface_from_memory(ply, "ply");
    REQUIRE(m.num_triangles() == 2);
    CHECK(m.triangles[0] == Tri{0, 1, 2});
    CHECK(m.triangles[1] == Tri{2, 1, 3});
}

namespace {
SurfaceMesh small_mesh() {
    SurfaceMesh m;
    // an octahedron with irrational-ish coordinates
    m.points = {Point(1.0 / 3, 0, 0), Point(-0.1, 0, 0), Point(0, 2.0 / 7, 0), Point(0, -1e-7, 0), Point(0, 0, 1e10),
                Point(0, 0, -std::sqrt(2.0))};
    m.triangles = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
    for (Index i = 0; i < 8; ++i) m.source_polygon.push_back(i);
    return m;
}
}  // namespace

TEST_CASE("write_surface / read_surface round trip in every format") {
    const SurfaceMesh m = small_mesh();
    for (const char* ext : {".obj", ".off", ".ply", ".stl", ".OBJ"}) {
        CAPTURE(ext);
        const auto p = tmp_file(std::string("roundtrip") + ext);
        write_surface(m, p);
        CHECK_FALSE(std::filesystem::exists(p.string() + ".hexgen-tmp"));
        const SurfaceMesh r = read_surface(p);
        REQUIRE(r.num_points() == m.num_points());
        REQUIRE(r.num_triangles() == m.num_triangles());
        if (std::string(ext) == ".stl") {
            // welded in order of first appearance, float32 corners
            for (Index t = 0; t < m.num_triangles(); ++t)
                for (int k = 0; k < 3; ++k)
                    CHECK(r.points[r.triangles[t][k]] == m.points[m.triangles[t][k]].cast<float>().cast<double>());
        } else {
            CHECK(r.triangles == m.triangles);
            CHECK(r.points == m.points);  // exact
        }
    }
    CHECK_THROWS_AS(write_surface(m, tmp_file("x.vtk")), Error);
}

TEST_CASE("PLY big-endian binary and ascii round trips with odd types") {
    // write a big-endian PLY by hand: vertex (uchar tag, float64 x, float32 y, int32 z), face list ushort uint32
    std::string b = "ply\r\nformat binary_big_endian 1.0\r\nelement vertex 3\r\nproperty uchar tag\r\nproperty float64 x\r\n"
                    "property float32 y\r\nproperty int32 z\r\nelement face 1\r\nproperty list ushort uint vertex_indices\r\n"
                    "end_header\r\n";
    auto be = [&](const void* p, std::size_t n) {
        const unsigned char* c = static_cast<const unsigned char*>(p);
        for (std::size_t i = 0; i < n; ++i) b.push_back(static_cast<char>(c[n - 1 - i]));  // host is little-endian
    };
    const double xs[3] = {0.125, 1.0 / 3, -2};
    const float ys[3] = {0, 1.5f, -1};
    const std::int32_t zs[3] = {0, -7, 123456};
    for (int i = 0; i < 3; ++i) {
        b.push_back('\x07');
        be(&xs[i], 8), be(&ys[i], 4), be(&zs[i], 4);
    }
    const std::uint16_t k = 3;
    be(&k, 2);
    for (std::uint32_t v : {2u, 1u, 0u}) be(&v, 4);
    const SurfaceMesh m = read_surface_from_memory(b, "ply", "be.ply");
    REQUIRE(m.num_points() == 3);
    CHECK(m.points[1] == Point(1.0 / 3, 1.5, -7));
    CHECK(m.points[2] == Point(-2, -1, 123456));
    REQUIRE(m.num_triangles() == 1);
    CHECK(m.triangles[0] == Tri{2, 1, 0});

    // little-endian writer output reads back; ascii with the same data reads back
    const std::string le = write_surface_to_memory(m, "ply");
    const SurfaceMesh m2 = read_surface_from_memory(le, "ply");
    CHECK(m2.points == m.points);
    CHECK(m2.triangles == m.triangles);
    std::string ascii = "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\n"
                        "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
    for (const Point& p : m.points) {
        char buf[128];
        std::snprintf(buf, sizeof buf, "%.17g %.17g %.17g\n", p.x(), p.y(), p.z());
        ascii += buf;
    }
    ascii += "3 2 1 0\n";
    const SurfaceMesh m3 = read_surface_from_memory(ascii, "ply");
    CHECK(m3.points == m.points);
    CHECK(m3.triangles == m.triangles);
}

TEST_CASE("write_surface does not replace the target when the folder is missing") {
    const SurfaceMesh m = small_mesh();
    CHECK_THROWS_AS(write_surface(m, tmp_file("no/such/folder/x.obj")), Error);
    // bad index: nothing written
    SurfaceMesh bad = m;
    bad.triangles[0][1] = 99;
    const auto p = tmp_file("bad_index.off");
    std::filesystem::remove(p);
    CHECK_THROWS_AS(write_surface(bad, p), Error);
    CHECK_FALSE(std::filesystem::exists(p));
}

TEST_CASE("read_surface: format by extension, any case") {
    const std::string off = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    const auto p = write_bytes("upper.OFF", off);
    CHECK(read_surface(p).num_triangles() == 1);
}
