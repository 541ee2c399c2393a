// Replays every fuzzer regression input (tests/fuzz/regressions/*.<fmt>) and seed (tests/fuzz/corpus/<fmt>/)
// through read_surface_from_memory and diagnose_surface: each must either succeed with a valid mesh or
// throw hexgen::Error, never crash or throw anything else.
#include <doctest/doctest.h>
#include <hexgen/core/error.hpp>
#include <hexgen/geometry/surface_diagnostics.hpp>
#include <hexgen/io/read_surface.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "test_support.hpp"

using namespace hexgen;
namespace fs = std::filesystem;
using hexgen_test::slurp;

namespace {

/// 1 when read fine, 0 when a hexgen::Error was thrown.
int replay(const fs::path& p, const std::string& format) {
    const std::string bytes = slurp(p);
    try {
        const SurfaceMesh m = read_surface_from_memory(bytes, format, p.filename().string());
        bool ok = m.source_polygon.size() == m.triangles.size() && !m.triangles.empty();
        for (const Tri& t : m.triangles)
            for (Index v : t) ok &= v >= 0 && v < m.num_points();
        CHECK(ok);
        SurfaceDiagnosticsOptions opt;
        opt.max_intersection_work = 2'000'000;
        CHECK(diagnose_surface(m, opt).num_triangles == m.num_triangles());
        return 1;
    } catch (const Error& e) {
        CHECK(std::string(e.what()).find(p.filename().string()) != std::string::npos);
        return 0;
    }
}

}  // namespace

TEST_CASE("fuzzer regression inputs and seeds never crash the readers") {
    const fs::path root = fs::path(HEXGEN_SOURCE_DIR) / "tests" / "fuzz";
    if (!fs::is_directory(root)) {
        MESSAGE("skipped: " << root.string() << " not found");
        return;
    }
    int files = 0, seeds_ok = 0;
    if (fs::is_directory(root / "regressions"))
        for (const auto& e : fs::directory_iterator(root / "regressions")) {
            if (!e.is_regular_file()) continue;
            std::string ext = e.path().extension().string();
            if (ext.size() < 2) continue;
            ext.erase(0, 1);
            if (ext != "obj" && ext != "stl" && ext != "off" && ext != "ply") continue;
            CAPTURE(e.path().string());
            CHECK_NOTHROW(replay(e.path(), ext));
            ++files;
        }
    for (const char* fmt : {"obj", "stl", "off", "ply"}) {
        const fs::path dir = root / "corpus" / fmt;
        if (!fs::is_directory(dir)) continue;
        for (const auto& e : fs::directory_iterator(dir)) {
            if (!e.is_regular_file()) continue;
            CAPTURE(e.path().string());
            seeds_ok += replay(e.path(), fmt);  // the seeds are valid files
            ++files;
        }
    }
    MESSAGE(files << " fuzz files replayed");
    CHECK(seeds_ok >= 4);
}
