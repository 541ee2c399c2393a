// Tests of pipeline/inspect.hpp (the hexgen-inspect program, called in-process through inspect_main):
// usage handling, every public surface, malformed files, hex meshes in every format, the demo surface.
#include <doctest/doctest.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <hexgen/io/write_mesh.hpp>
#include <hexgen/pipeline/inspect.hpp>

#include "test_support.hpp"

using namespace hexgen;

namespace {
struct Run {
    int code = -1;
    std::string out, err;
};
Run inspect(std::vector<std::string> args) {
    args.insert(args.begin(), "hexgen-inspect");
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    std::ostringstream out, err;
    Run r;
    r.code = inspect_main(static_cast<int>(args.size()), argv.data(), out, err);
    r.out = out.str();
    r.err = err.str();
    return r;
}
void write_text(const std::filesystem::path& p, const std::string& s) {
    std::ofstream f(p, std::ios::binary);
    f << s;
}
/// Runs python's json.loads on a file; true when it parses (or when there is no python to ask).
bool json_parses(const std::string& text, const std::string& name) {
    if (!hexgen_test::have_python()) return true;
    const auto p = hexgen_test::tmp_file(name);
    write_text(p, text);
    return hexgen_test::run("\"" HEXGEN_PYTHON3 "\" -c \"import json,sys; json.load(open(sys.argv[1]))\" \"" + p.string() +
                            "\"") == 0;
}
HexMesh grid_mesh(int n) {
    HexMesh m;
    auto id = [n](int i, int j, int k) { return i + (n + 1) * (j + (n + 1) * k); };
    for (int k = 0; k <= n; ++k)
        for (int j = 0; j <= n; ++j)
            for (int i = 0; i <= n; ++i) m.points.emplace_back(i, j, k);
    for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i)
                m.hexes.push_back({id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k), id(i, j, k + 1),
                                   id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)});
    return m;
}
}  // namespace

TEST_CASE("inspect: usage, help and version") {
    Run r = inspect({});
    CHECK(r.code == 2);
    CHECK(r.err.find("no input file") != std::string::npos);
    r = inspect({"--bogus", "x.obj"});
    CHECK(r.code == 2);
    CHECK(r.err.find("unknown option '--bogus'") != std::string::npos);
    CHECK(inspect({"a.obj", "b.obj"}).code == 2);
    CHECK(inspect({"--threads", "many", "a.obj"}).code == 2);
    CHECK(inspect({"--threads"}).code == 2);
    CHECK(inspect({"--demo-surface"}).code == 2);
    r = inspect({"--help"});
    CHECK(r.code == 0);
    CHECK(r.out.find("usage: hexgen-inspect") != std::string::npos);
    r = inspect({"--version"});
    CHECK(r.code == 0);
    CHECK(r.out == "hexgen-inspect " HEXGEN_VERSION_STRING "\n");
}

TEST_CASE("inspect: every public surface is read and reported (exit 0), with the README's facts") {
    if (!hexgen_test::have_data()) {
        MESSAGE("skipped: public data not found in " HEXGEN_DATA_DIR);
        return;
    }
    int seen = 0;
    std::vector<std::filesystem::path> files;
    for (const auto& e : std::filesystem::directory_iterator(HEXGEN_DATA_DIR)) files.push_back(e.path());
    std::sort(files.begin(), files.end());
    for (const auto& p : files) {
        const std::string ext = p.extension().string();
        if (ext != ".obj" && ext != ".stl" && ext != ".off" && ext != ".ply") continue;
        CAPTURE(p.filename().string());
        const Run r = inspect({p.string(), "--threads", "2"});
        CHECK(r.code == 0);
        CHECK(r.err.empty());
        CHECK(r.out.find("surface (") != std::string::npos);
        ++seen;
    }
    CHECK(seen >= 27);
    for (const char* name : hexgen_test::closed_models) {
        const auto p = hexgen_test::data_file(name);
        if (p.empty()) continue;
        CAPTURE(name);
        const Run r = inspect({p.string()});
        CHECK(r.code == 0);
        CHECK(r.out.find("closed: yes") != std::string::npos);
        CHECK(r.out.find("manifold: yes") != std::string::npos);
    }
    auto report = [](const char* name) {
        const auto p = hexgen_test::data_file(name);
        return p.empty() ? std::string() : inspect({p.string()}).out;
    };
    CHECK(report("knot2.off").find("components: 2, genus 2") != std::string::npos);
    CHECK(report("fertility.off").find("genus 4") != std::string::npos);
    CHECK(report("pig.stl").find("closed: no") != std::string::npos);
    CHECK(report("tetrahedron.off").find("orientation: inward") != std::string::npos);
    CHECK(report("blobby-shuffled.off").find("orientation: inconsistent") != std::string::npos);
    const auto cow = hexgen_test::data_file("cow.off");
    if (!cow.empty()) {
        const Run j = inspect({cow.string(), "--json"});
        CHECK(j.code == 0);
        CHECK(j.out.rfind("{\"file\":", 0) == 0);
        CHECK(j.out.find("\"kind\":\"surface\"") != std::string::npos);
        CHECK(json_parses(j.out, "inspect_cow.json"));
    }
}

TEST_CASE("inspect: malformed surfaces exit 1 with the file and position in one line") {
    const auto stl = hexgen_test::tmp_file("inspect_truncated.stl");
    {
        std::string bytes(80, ' ');
        const std::uint32_t n = 10;  // claims 10 facets, holds one
        bytes.append(reinterpret_cast<const char*>(&n), 4);
        bytes.append(50, '\0');
        write_text(stl, bytes);
    }
    Run r = inspect({stl.string()});
    CHECK(r.code == 1);
    CHECK(r.err.rfind("hexgen-inspect: " + stl.string() + ": byte ", 0) == 0);
    CHECK(r.err.find('\n') == r.err.size() - 1);
    CHECK(r.out.empty());

    const auto obj = hexgen_test::tmp_file("inspect_index0.obj");
    write_text(obj, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n");
    r = inspect({obj.string()});
    CHECK(r.code == 1);
    CHECK(r.err.rfind("hexgen-inspect: " + obj.string() + ":4: ", 0) == 0);
    CHECK(r.err.find("index 0") != std::string::npos);

    const auto off = hexgen_test::tmp_file("inspect_nan.off");
    write_text(off, "OFF\n3 1 0\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n");
    r = inspect({off.string()});
    CHECK(r.code == 1);
    CHECK(r.err.rfind("hexgen-inspect: " + off.string() + ":4: ", 0) == 0);

    r = inspect({hexgen_test::tmp_file("no_such_file.ply").string()});
    CHECK(r.code == 1);
    CHECK(r.err.find("no_such_file.ply") != std::string::npos);
    r = inspect({hexgen_test::tmp_file("notes.txt").string()});
    CHECK(r.code == 1);
    CHECK(r.err.find("unknown file type") != std::string::npos);
}

TEST_CASE("inspect: the demo surface is a closed genus-0 outward surface") {
    const SurfaceMesh s = demo_surface(6);
    CHECK(s.triangles.size() == 12u * 36u);
    CHECK(s.points.size() == 6u * 36u + 2u);
    const auto off = hexgen_test::tmp_file("inspect_demo.off");
    std::filesystem::remove(off);
    Run r = inspect({"--demo-surface", off.string()});
    CHECK(r.code == 0);
    REQUIRE(std::filesystem::exists(off));
    r = inspect({off.string()});
    CHECK(r.code == 0);
    CHECK(r.out.find("closed: yes") != std::string::npos);
    CHECK(r.out.find("manifold: yes") != std::string::npos);
    CHECK(r.out.find("orientation: outward") != std::string::npos);
    CHECK(r.out.find("components: 1, genus 0") != std::string::npos);
    CHECK(r.out.find("self-intersecting triangle pairs: 0") != std::string::npos);
    CHECK(inspect({"--demo-surface", hexgen_test::tmp_file("no/such/dir/demo.off").string()}).code == 1);
}

#if HEXGEN_INSPECT_HAS_READ_MESH
TEST_CASE("inspect: a valid hex mesh in every format exits 0 with quality and validity") {
    HexMesh m = grid_mesh(3);
    compute_boundary(m);
    auto& level = m.cell_attributes["level"];
    for (Index h = 0; h < m.num_hexes(); ++h) level.push_back(h % 3 + 1);
    for (const char* ext : {".vtu", ".vtk", ".msh", ".mesh", ".inp"}) {
        CAPTURE(ext);
        const auto p = hexgen_test::tmp_file(std::string("inspect_grid") + ext);
        write_mesh(m, p);
        Run r = inspect({p.string()});
        CHECK(r.code == 0);
        CHECK(r.err.empty());
        CHECK(r.out.find("27 hexes") != std::string::npos);
        CHECK(r.out.find("scaled Jacobian: min 1.0000") != std::string::npos);
        CHECK(r.out.find("histogram") != std::string::npos);
        CHECK(r.out.find("\nvalid\n") != std::string::npos);
        if (std::string(ext) == ".vtu" || std::string(ext) == ".vtk") CHECK(r.out.find("cell attribute level: 1 .. 3") != std::string::npos);
        r = inspect({p.string(), "--json"});
        CHECK(r.code == 0);
        CHECK(r.out.find("\"valid\":true") != std::string::npos);
        CHECK(r.out.find("\"kind\":\"hex_mesh\"") != std::string::npos);
        CHECK(json_parses(r.out, std::string("inspect_grid") + ext + ".json"));
    }
}

TEST_CASE("inspect: a hex mesh with hanging nodes or an inverted hex exits 1 and says why") {
    HexMesh m = grid_mesh(1);
    const HexMesh fine = grid_mesh(2);
    const Index base = m.num_points();
    for (const Point& p : fine.points) m.points.push_back(Point(1, 0, 0) + 0.5 * p);
    for (Hex h : fine.hexes) {
        for (Index& i : h) i += base;
        m.hexes.push_back(h);
    }
    const auto p = hexgen_test::tmp_file("inspect_hanging.vtk");
    write_mesh(m, p);
    Run r = inspect({p.string()});
    CHECK(r.code == 1);
    CHECK(r.err.rfind("hexgen-inspect: " + p.string() + ": invalid hex mesh: ", 0) == 0);
    CHECK(r.err.find("hanging node") != std::string::npos);
    CHECK(r.out.find("INVALID") != std::string::npos);

    HexMesh inv = grid_mesh(2);
    Hex& h = inv.hexes[3];
    h = {h[4], h[5], h[6], h[7], h[0], h[1], h[2], h[3]};
    const auto q = hexgen_test::tmp_file("inspect_inverted.vtu");
    write_mesh(inv, q);
    r = inspect({q.string(), "--json"});
    CHECK(r.code == 1);
    CHECK(r.out.find("\"valid\":false") != std::string::npos);
    CHECK(r.out.find("\"inverted_hexes\":1") != std::string::npos);
    CHECK(r.err.find("1 inverted hex") != std::string::npos);

    const auto bad = hexgen_test::tmp_file("inspect_bad.vtk");
    write_text(bad, "# vtk DataFile Version 3.0\nbad\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 2 double\n0 0 0\n");
    r = inspect({bad.string()});
    CHECK(r.code == 1);
    CHECK(r.err.rfind("hexgen-inspect: " + bad.string() + ":", 0) == 0);
}
#endif
