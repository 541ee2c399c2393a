// Surface readers on bad input: each case is a hexgen::Error whose what() names the file and a line
// (text) or byte offset (binary); none crashes, hangs or allocates what the file cannot hold.
#include <doctest/doctest.h>
#include <hexgen/core/error.hpp>
#include <hexgen/io/read_surface.hpp>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "test_support.hpp"

using namespace hexgen;
using hexgen_test::tmp_file;

namespace {

std::filesystem::path write_bytes(const std::string& name, std::string_view bytes) {
    const auto p = tmp_file(name);
    std::ofstream(p, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    return p;
}

/// Reads the file, expects an Error; returns it for further checks.
Error expect_error(const std::filesystem::path& p) {
    try {
        (void)read_surface(p);
    } catch (const Error& e) {
        const std::string w = e.what();
        CAPTURE(w);
        CHECK(w.find(p.string()) != std::string::npos);
        return e;
    } catch (const std::exception& e) {
        FAIL("not a hexgen::Error: " << e.what());
    }
    FAIL("no error for " << p.string());
    return Error("unreachable");
}

void expect_line(const std::string& name, std::string_view bytes, std::int64_t line, const char* words) {
    CAPTURE(name);
    const Error e = expect_error(write_bytes(name, bytes));
    const std::string what = e.what();
    CAPTURE(what);
    CHECK(e.where().line == line);
    CHECK(std::string(e.what()).find(":" + std::to_string(line) + ":") != std::string::npos);
    CHECK(std::string(e.what()).find(words) != std::string::npos);
}

void expect_byte(const std::string& name, std::string_view bytes, std::int64_t byte, const char* words) {
    CAPTURE(name);
    const Error e = expect_error(write_bytes(name, bytes));
    const std::string what = e.what();
    CAPTURE(what);
    CHECK(e.where().byte_offset == byte);
    CHECK(std::string(e.what()).find("byte " + std::to_string(byte)) != std::string::npos);
    CHECK(std::string(e.what()).find(words) != std::string::npos);
}

std::string binary_stl(std::uint32_t declared, int actual, float bad = 0.0f) {
    std::string b(80, ' ');
    b.append(reinterpret_cast<const char*>(&declared), 4);
    for (int f = 0; f < actual; ++f) {
        const float v[12] = {0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, bad};
        b.append(reinterpret_cast<const char*>(v), 48);
        b.append(2, '\0');
    }
    return b;
}

const char* ply_head =
    "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
    "element face 1\nproperty list uchar int vertex_indices\nend_header\n";

}  // namespace

TEST_CASE("OBJ errors: index 0, out of range, NaN, bad number, short face") {
    expect_line("zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", 4, "index 0");
    expect_line("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n# c\nf 1 2 4\n", 5, "out of range");
    expect_line("negrange.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n", 4, "out of range");
    expect_line("nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", 2, "not finite");
    expect_line("inf.obj", "v 0 0 0\nv 1 0 0\nv 0 1e999 0\nf 1 2 3\n", 3, "not finite");
    expect_line("word.obj", "v 0 0 0\nv 1 x 0\n", 2, "expected a number");
    expect_line("short.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n", 3, "at least 3");
    expect_error(write_bytes("notris.obj", "v 0 0 0\n# nothing else\n"));
}

TEST_CASE("STL errors: truncated binary, 2^32 facets, NaN, small garbage, bad ascii") {
    // truncated: header says 10 facets, 3 present
    expect_byte("trunc.stl", binary_stl(10, 3), 80, "declares 10 facets");
    // 2^32 - 1 facets with a 134-byte file: an Error, not a 200 GB allocation
    expect_byte("huge.stl", binary_stl(0xffffffffu, 1), 80, "4294967295 facets");
    // NaN corner in facet 1: byte offset of that corner
    {
        std::string b = binary_stl(2, 2);
        const float nan = std::numeric_limits<float>::quiet_NaN();
        std::memcpy(b.data() + 84 + 50 + 12 + 12, &nan, 4);
        expect_byte("nan.stl", b, 84 + 50 + 24, "not finite");
    }
    expect_byte("tiny.stl", std::string("\x01\x02\x03", 3), 0, "neither ASCII STL nor a binary STL");
    expect_line("ascii_bad.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 zz\n", 5,
                "expected a number");
    expect_line("ascii_word.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nbanana\n", 5, "unexpected");
    expect_error(write_bytes("ascii_empty.stl", "solid x\nendsolid x\n"));
}

TEST_CASE("OFF errors: NaN, counts beyond the file, bad index, missing header") {
    expect_line("nan.off", "OFF\n3 1 0\n0 0 0\n1 0 nan\n0 1 0\n3 0 1 2\n", 4, "not finite");
    expect_line("count.off", "OFF\n2000000000 1 0\n0 0 0\n", 2, "cannot fit");
    expect_line("count_same_line.off", "OFF 3 100 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", 1, "cannot fit");
    expect_line("index.off", "OFF\n# c\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", 7, "out of range");
    expect_line("notoff.off", "PLY\n3 1 0\n", 1, "not an OFF file");
    expect_line("trunc.off", "OFF\n3 1 0\n0.000 0.000 0.000\n1.000 0 0\n0 1.000 0\n3 0 1", 6, "more than the remaining");
    expect_line("trunc2.off", "OFF\n3 1 0\n0.000 0.000 0.000\n1.000 0 0\n0 1.000 0\n3 0 1    ", 6, "expected an integer");
    expect_line("comments.off", "# only\n# comments\n", 3, "no OFF header");
}

TEST_CASE("PLY errors: NaN, more vertices declared than present, index range, truncated binary") {
    expect_line("nan.ply", std::string(ply_head) + "0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n", 11, "not finite");
    expect_line("range.ply", std::string(ply_head) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n", 13, "out of range");
    // more vertices declared than present (ascii): the count check fires at the element line
    {
        std::string h = ply_head;
        h.replace(h.find("vertex 3"), 8, "vertex 3000000");
        expect_line("count.ply", h + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", 3, "cannot fit");
    }
    // ... and a small overcount that passes the size bound runs out of data with a line number
    {
        std::string h = ply_head;
        h.replace(h.find("vertex 3"), 8, "vertex 4");
        expect_line("count2.ply", h + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", 13, "more than the remaining");
    }
    // binary: 1000 vertices declared, 2 present
    {
        std::string b = "ply\nformat binary_little_endian 1.0\nelement vertex 1000\nproperty float x\nproperty float y\n"
                        "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
        const std::size_t data = b.size();
        b.append(24, '\0');
        expect_byte("count_bin.ply", b, static_cast<std::int64_t>(data), "declares 1000 items");
    }
    // binary NaN vertex 1
    {
        std::string b = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                        "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
        const std::size_t data = b.size();
        float v[9] = {0, 0, 0, 1, std::numeric_limits<float>::infinity(), 0, 0, 1, 0};
        b.append(reinterpret_cast<const char*>(v), sizeof v);
        b.push_back(3);
        for (std::int32_t i : {0, 1, 2}) b.append(reinterpret_cast<const char*>(&i), 4);
        expect_byte("nan_bin.ply", b, static_cast<std::int64_t>(data + 12), "not finite");
        // the same with finite vertices and a face list claiming 200 entries
        const float one = 1.0f;
        std::memcpy(b.data() + data + 16, &one, 4);
        CHECK(read_surface_from_memory(b, "ply").num_triangles() == 1);
        b[b.size() - 13] = static_cast<char>(200);
        expect_byte("list_bin.ply", b, static_cast<std::int64_t>(data + 36), "200 entries");
    }
    expect_line("header.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty quaternion x\n", 4, "unknown property type");
    expect_line("noend.ply", "ply\nformat ascii 1.0\nelement vertex 3\n", 4, "end_header");
}

TEST_CASE("empty file and unknown extension") {
    for (const char* n : {"empty.obj", "empty.stl", "empty.off", "empty.ply"}) {
        const Error e = expect_error(write_bytes(n, ""));
        CHECK(std::string(e.what()).find("empty") != std::string::npos);
    }
    const Error e = expect_error(write_bytes("mesh.xyz", "v 0 0 0\n"));
    CHECK(std::string(e.what()).find("unknown surface file extension") != std::string::npos);
    const Error missing = expect_error(tmp_file("does_not_exist.obj"));
    CHECK(std::string(missing.what()).find("cannot open") != std::string::npos);
    CHECK_THROWS_AS(read_surface_from_memory("x", "vtk", "m.vtk"), Error);
}

TEST_CASE("in-memory errors carry the given name") {
    try {
        (void)read_surface_from_memory("v 0 0 0\nf 1 1 0\n", "obj", "buffer-7");
        FAIL("no error");
    } catch (const Error& e) {
        CHECK(std::string(e.what()).rfind("buffer-7:2:", 0) == 0);
    }
}
