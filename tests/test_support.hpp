// Helpers shared by the test suites: where the public data and the scratch folder are, and how to
// run an external client (gmsh, the system python3 with meshio / vtk).
#pragma once
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace hexgen_test {

/// Path of a file in ../shared/data (HEXGEN_DATA_DIR), or an empty path when the folder is absent.
inline std::filesystem::path data_file(const std::string& name) {
    std::filesystem::path p = std::filesystem::path(HEXGEN_DATA_DIR) / name;
    return std::filesystem::exists(p) ? p : std::filesystem::path{};
}
/// True when the public data folder exists; tests that need it return early (skip) otherwise.
inline bool have_data() { return std::filesystem::is_directory(HEXGEN_DATA_DIR); }

/// A scratch path in the build tree for files a test writes.
inline std::filesystem::path tmp_file(const std::string& name) {
    return std::filesystem::path(HEXGEN_TEST_TMP) / name;
}

/// The whole content of a file as bytes (empty when it cannot be read).
inline std::string slurp(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

/// Runs a shell command, returns its exit status (0 = success).
inline int run(const std::string& command) {
    int rc = std::system(command.c_str());
    return rc == -1 ? -1 : WEXITSTATUS(rc);
}
inline bool have_python() { return std::string(HEXGEN_PYTHON3).find("NOTFOUND") == std::string::npos; }
inline bool have_gmsh() { return std::string(HEXGEN_GMSH).find("NOTFOUND") == std::string::npos; }

/// Closed models of the public set (for "every closed model" tests).
inline const char* const closed_models[] = {
    "bunny.obj", "igea.ply", "decimated-max.obj", "armadillo.obj", "spot.obj", "fertility.off",
    "fandisk.obj", "joint.off", "anchor_dense.off", "hook.stl", "lever.stl", "part.off",
    "pinion.off", "cheese.off", "sphere.off", "ellipsoid.off", "cube.off", "tetrahedron.off"};

}  // namespace hexgen_test

#define HEXGEN_REQUIRE_DATA(path)                                   \
    if ((path).empty()) {                                           \
        MESSAGE("skipped: public data not found in " HEXGEN_DATA_DIR); \
        return;                                                     \
    }
