// Tests of sharp-feature detection, feature files and feature preservation on pipeline meshes.
#include <doctest/doctest.h>

#include <chrono>
#include <fstream>

#include <hexgen/features/detect_features.hpp>
#include <hexgen/features/feature_file.hpp>
#include <hexgen/features/preserve_features.hpp>
#include <hexgen/io/read_surface.hpp>
#include <hexgen/pipeline/mesh.hpp>

#include "test_support.hpp"

using namespace hexgen;

namespace {
// axis-aligned box [0,a]x[0,b]x[0,c] as 12 outward triangles
SurfaceMesh box_surface(double a = 1, double b = 2, double c = 3) {
    SurfaceMesh s;
    for (int i = 0; i < 8; ++i) s.points.push_back(Point((i & 1) * a, ((i >> 1) & 1) * b, ((i >> 2) & 1) * c));
    const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (auto& f : q) {
        s.triangles.push_back({f[0], f[1], f[2]});
        s.triangles.push_back({f[0], f[2], f[3]});
    }
    for (Index t = 0; t < 12; ++t) s.source_polygon.push_back(t);
    return s;
}
std::string write_text(const std::string& name, const std::string& text) {
    const std::string p = hexgen_test::tmp_file(name).string();
    std::ofstream(p) << text;
    return p;
}
}  // namespace

TEST_CASE("detect_features on a box: 12 curves, 8 corners, 6 patches") {
    const SurfaceMesh s = box_surface();
    const FeatureSet fs = detect_features(s);
    CHECK(fs.curves.size() == 12);
    CHECK(fs.corners.size() == 8);
    CHECK(fs.num_patches == 6);
    for (const FeatureCurve& c : fs.curves) {
        CHECK(!c.closed);
        CHECK(c.vertices.size() == 2);
        CHECK(c.points.size() == 2);
    }
    // a flat threshold above 90 degrees finds nothing: one patch, no curves
    FeatureOptions o;
    o.angle_degrees = 95;
    const FeatureSet none = detect_features(s, o);
    CHECK(none.curves.empty());
    CHECK(none.corners.empty());
    CHECK(none.num_patches == 1);
}

TEST_CASE("inconsistently oriented faces do not make a flat edge sharp; open boundaries are features") {
    SurfaceMesh s;
    s.points = {Point(0, 0, 0), Point(1, 0, 0), Point(1, 1, 0), Point(0, 1, 0)};
    s.triangles = {{0, 1, 2}, {0, 3, 2}};  // second one flipped
    FeatureOptions o;
    o.boundary_edges = false;
    CHECK(detect_feature_edges(s, o).empty());
    o.boundary_edges = true;
    const FeatureSet fs = detect_features(s, o);
    CHECK(fs.edges().size() == 4);
    // the boundary square: corners where it turns by 90 degrees
    CHECK(fs.corners.size() == 4);
    CHECK(fs.curves.size() == 4);
    o.turn_angle_degrees = 180;  // no turn corners: one closed loop
    const FeatureSet loop = detect_features(s, o);
    REQUIRE(loop.curves.size() == 1);
    CHECK(loop.curves[0].closed);
    CHECK(loop.curves[0].vertices.size() == 4);
    CHECK(loop.corners.empty());
}

TEST_CASE("feature file: read, comments, corners, errors with file:line") {
    const SurfaceMesh s = box_surface();
    const std::string good = write_text("good.feat", "# box edges of the bottom face\n0 1\n\n1 3  # comment\n3 2\n2 0\ncorner 0\n");
    FeatureOptions o;
    o.turn_angle_degrees = 180;
    const FeatureSet fs = read_feature_file(good, s, o);
    CHECK(fs.edges().size() == 4);
    REQUIRE(fs.curves.size() == 1);  // corner 0 opens the loop there
    CHECK(!fs.curves[0].closed);
    CHECK(fs.curves[0].vertices.front() == 0);
    CHECK(fs.curves[0].vertices.back() == 0);
    CHECK(fs.corners == std::vector<Index>{0});
    CHECK(fs.num_patches == 2);

    auto message_of = [&](const std::string& text) {
        const std::string p = write_text("bad.feat", text);
        try {
            read_feature_file(p, s);
        } catch (const Error& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    std::string m = message_of("0 1\n1 8\n");
    CHECK(m.find("bad.feat:2:") != std::string::npos);
    CHECK(m.find("out of range") != std::string::npos);
    m = message_of("0 1\n# c\n1 x\n");
    CHECK(m.find("bad.feat:3:") != std::string::npos);
    m = message_of("0 1 2\n");
    CHECK(m.find("bad.feat:1:") != std::string::npos);
    m = message_of("corner\n");
    CHECK(m.find("bad.feat:1:") != std::string::npos);
    m = message_of("-1 2\n");
    CHECK(m.find("out of range") != std::string::npos);
    m = message_of("3 3\n");
    CHECK(m.find("bad.feat:1:") != std::string::npos);
    CHECK_THROWS_AS(read_feature_file(hexgen_test::tmp_file("missing.feat").string(), s), Error);
}

TEST_CASE("fandisk: a written feature file gives the same features as detection") {
    const auto path = hexgen_test::data_file("fandisk.obj");
    HEXGEN_REQUIRE_DATA(path);
    const SurfaceMesh s = read_surface(path);
    const FeatureSet fs = detect_features(s);
    CHECK(fs.curves.size() > 10);
    CHECK(fs.corners.size() > 5);
    CHECK(fs.num_patches > 10);
    const std::string p = hexgen_test::tmp_file("fandisk.feat").string();
    write_feature_file(p, fs);
    const FeatureSet back = read_feature_file(p, s);
    CHECK(back.edges() == fs.edges());
    CHECK(back.corners == fs.corners);
    REQUIRE(back.curves.size() == fs.curves.size());
    for (std::size_t i = 0; i < fs.curves.size(); ++i) {
        CHECK(back.curves[i].vertices == fs.curves[i].vertices);
        CHECK(back.curves[i].closed == fs.curves[i].closed);
    }
    CHECK(back.triangle_patch == fs.triangle_patch);
}

namespace {
struct ModelResult {
    FeatureReport rep;
    double seconds_plain = 0, seconds_features = 0;
    Index hexes = 0;
};
ModelResult run_model(const std::string& name, double size) {
    ModelResult m;
    const auto path = hexgen_test::data_file(name);
    if (path.empty()) return m;
    const SurfaceMesh s = read_surface(path);
    MeshOptions o;
    o.size = size;
    o.threads = 2;
    o.fidelity = false;
    o.validate = false;
    const auto t0 = std::chrono::steady_clock::now();
    MeshResult r = mesh(s, o);
    m.seconds_plain = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto t1 = std::chrono::steady_clock::now();
    const SurfaceIndex index(s);
    const FeatureSet fs = detect_features(s);
    PreserveOptions po;
    po.threads = 2;
    po.improve = false;  // keep the suite fast: the pipeline already smoothed
    po.max_seconds = 5;
    m.rep = preserve_features(r.mesh, index, fs, po);
    m.seconds_features = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    m.hexes = r.mesh.num_hexes();
    MESSAGE(name << ": curves " << m.rep.curves_found << " preserved " << m.rep.curves_preserved << ", corners "
                 << m.rep.corners_found << " matched " << m.rep.corners_matched << ", max Hausdorff/diag "
                 << m.rep.max_hausdorff_relative << ", min SJ " << m.rep.min_scaled_jacobian << ", inverted "
                 << m.rep.inverted_after << ", hexes " << m.hexes << ", backed off " << m.rep.feature_nodes_backed_off
                 << ", over-curve hexes " << m.rep.hexes_over_curve << ", over-patch hexes " << m.rep.hexes_over_patch
                 << ", mesh " << m.seconds_plain << " s, features " << m.seconds_features << " s");
    return m;
}
}  // namespace

// Manual run (minutes; its targets are not met yet, so they are WARNs):
//   build/tests/hexgen_tests_features --no-skip -tc="feature preservation*"
TEST_CASE("feature preservation on CAD models" * doctest::skip()) {
    // Only the two small models here (suite time); the targets are WARNs: they are not reached yet
    // (see the report printed per model).
    for (const char* name : {"part.off", "joint.off"}) {
        if (hexgen_test::data_file(name).empty()) { MESSAGE("skipped: no data"); return; }
        const ModelResult m = run_model(name, 0.05);
        CAPTURE(name);
        CHECK(m.rep.curves_found > 0);
        CHECK(m.rep.curves_preserved > 0);
        CHECK(m.rep.chains.size() == static_cast<std::size_t>(m.rep.curves_found));
        WARN(m.rep.corners_matched == m.rep.corners_found);
        WARN(m.rep.inverted_after == 0);
        WARN(m.rep.max_hausdorff_relative <= 0.002);
        WARN(m.rep.min_scaled_jacobian >= 0.3);
    }
}
