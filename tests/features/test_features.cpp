// Tests of sharp-feature detection, feature files and feature preservation on pipeline meshes.
#include <doctest/doctest.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>

#include <hexgen/features/detect_features.hpp>
#include <hexgen/features/feature_file.hpp>
#include <hexgen/features/preserve_features.hpp>
#include <hexgen/io/read_surface.hpp>
#include <hexgen/pipeline/mesh.hpp>

#include "box_triangles.hpp"
#include "test_support.hpp"

using namespace hexgen;

namespace {
SurfaceMesh box_surface(double a = 1, double b = 2, double c = 3) { return hexgen_test::box_triangles(a, b, c); }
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
// the box, turned off the tree axes (20 degrees about z, 12 about x), so that its edges cross the cells
SurfaceMesh turned_box() {
    SurfaceMesh s = box_surface(1, 1.5, 2);
    const double a = 20 * 3.14159265358979323846 / 180, b = 12 * 3.14159265358979323846 / 180;
    for (Point& p : s.points) {
        const Point q(std::cos(a) * p.x() - std::sin(a) * p.y(), std::sin(a) * p.x() + std::cos(a) * p.y(), p.z());
        p = Point(q.x(), std::cos(b) * q.y() - std::sin(b) * q.z(), std::sin(b) * q.y() + std::cos(b) * q.z());
    }
    return s;
}
MeshOptions box_options() {
    MeshOptions o;
    o.size = 0.06;
    o.threads = 2;
    return o;
}
}  // namespace

TEST_CASE("pipeline with features off: the feature stage does nothing") {
    const MeshResult r = mesh(turned_box(), box_options());
    CHECK(!r.report.features.ran);
    bool has_stage = false;
    for (const auto& st : r.report.stages) has_stage |= st.name == "features";
    CHECK(has_stage);
}

TEST_CASE("pipeline with detected features on a turned box: edges become mesh edge chains, corners mesh vertices") {
    MeshOptions o = box_options();
    o.core_smooth_rounds = 0;  // no core smoothing and the paper's clearance, so that both runs have the same core
    o.clearance = 0.5;         // (features alone would use the octree clearance and the feature-constrained smoothing)
    const MeshResult plain = mesh(turned_box(), o);
    o.features.mode = MeshOptions::Features::Mode::detect;
    const MeshResult r = mesh(turned_box(), o);
    const auto& f = r.report.features;
    MESSAGE("turned box: " << f.curves_preserved << "/" << f.curves_found << " curves, " << f.corners_matched << "/"
                           << f.corners_found << " corners, max distance " << 100 * f.max_distance << "% (plain min SJ "
                           << plain.report.quality.min << ", features min SJ " << r.report.quality.min << ", reverted "
                           << f.reverted << ", " << f.seconds << " s)");
    CHECK(f.ran);
    CHECK(f.curves_found == 12);
    CHECK(f.corners_found == 8);
    CHECK(!f.reverted);
    CHECK(f.curves_preserved == 12);
    REQUIRE(f.curve_distance.size() == 12);
    for (const double d : f.curve_distance) CHECK(d >= 0);
    CHECK(f.max_distance < 0.2);
    // the guarded moves never invert a hex and the locked quality stage never lowers the minimum
    CHECK(r.report.quality.below_0 == 0);
    CHECK(r.report.quality.min >= plain.report.quality.min - 1e-9);
    // the targets, not reached yet on this mesh (see the message)
    WARN(f.corners_matched == 8);
    WARN(f.max_distance <= 0.002);
    WARN(f.curves_within_tolerance == 12);
    CHECK(r.report.valid);
    CHECK(r.report.topology_matches);
    // the JSON report carries the block
    const std::string j = to_json(r.report);
    CHECK(j.find("\"features\":{\"ran\":true") != std::string::npos);
    CHECK(j.find("\"curve_distance_relative\":[") != std::string::npos);
}

TEST_CASE("pipeline: a feature file gives the same mesh as detection; a bad file fails with file:line") {
    const SurfaceMesh s = turned_box();
    MeshOptions o = box_options();
    o.fidelity = false;
    o.features.mode = MeshOptions::Features::Mode::detect;
    const MeshResult det = mesh(s, o);
    const std::string p = hexgen_test::tmp_file("turned_box.feat").string();
    write_feature_file(p, detect_features(s));
    o.features.mode = MeshOptions::Features::Mode::file;
    o.features.file = p;
    const MeshResult fil = mesh(s, o);
    CHECK(fil.report.features.curves_found == det.report.features.curves_found);
    CHECK(fil.report.features.curves_preserved == det.report.features.curves_preserved);
    CHECK(fil.report.features.max_distance == det.report.features.max_distance);
    CHECK(fil.mesh.points == det.mesh.points);
    CHECK(fil.mesh.hexes == det.mesh.hexes);

    o.features.file = write_text("turned_box_bad.feat", "0 1\n1 3\n# fine so far\n3 99\n");
    const MeshResult bad = try_mesh(s, o);
    CHECK(!bad.report.ok);
    CHECK(bad.report.message.find("turned_box_bad.feat:4:") != std::string::npos);
    CHECK(bad.report.message.find("out of range") != std::string::npos);
    CHECK(bad.mesh.hexes.empty());
}

// Manual run over the CAD models through the pipeline (minutes; targets not all met yet: WARNs):
//   build/tests/hexgen_tests_features --no-skip -tc="feature preservation*"
TEST_CASE("feature preservation on CAD models" * doctest::skip()) {
    for (const char* name : {"fandisk.obj", "joint.off", "part.off", "anchor_dense.off", "pinion.off", "hook.stl"}) {
        const auto path = hexgen_test::data_file(name);
        if (path.empty()) { MESSAGE("skipped: no data"); return; }
        const SurfaceMesh s = read_surface(path);
        MeshOptions o;
        o.threads = 2;
        const MeshResult plain = try_mesh(s, o);
        o.features.mode = MeshOptions::Features::Mode::detect;
        const MeshResult r = try_mesh(s, o);
        CAPTURE(name);
        REQUIRE(r.report.ok);
        const auto& f = r.report.features;
        MESSAGE(name << ": curves " << f.curves_preserved << "/" << f.curves_found << " (" << f.curves_within_tolerance
                     << " within 0.2%), corners " << f.corners_matched << "/" << f.corners_found << ", max distance "
                     << 100 * f.max_distance << "%, min SJ " << r.report.quality.min << " (plain " << plain.report.quality.min
                     << "), inverted " << r.report.quality.below_0 << ", reverted " << f.reverted << ", time "
                     << r.report.seconds << " s (plain " << plain.report.seconds << " s)");
        CHECK(f.curves_found > 0);
        CHECK(r.report.quality.below_0 <= plain.report.quality.below_0);
        WARN(f.curves_preserved == f.curves_found);
        WARN(f.corners_matched == f.corners_found);
        WARN(f.max_distance <= 0.002);
        WARN(r.report.quality.min >= 0.3);
        WARN(r.report.seconds <= 1.5 * plain.report.seconds);
    }
}

namespace {
// test stages around the smoothing: the first records the locked vertices' positions, the second checks them
struct LockProbe {
    std::vector<Index>* ids;
    std::vector<Point>* where;
    static const char* name() { return "lock-probe"; }
    static MeshStage completes() { return MeshStage::final; }
    static bool is_prefix() { return false; }
    template <class State>
    void run(State& s, StageReport&) const {
        ids->clear();
        where->clear();
        for (std::size_t v = 0; v < s.locked.size(); ++v)
            if (s.locked[v]) ids->push_back(static_cast<Index>(v)), where->push_back(s.mesh.points[v]);
    }
};
struct LockCheck {
    const std::vector<Index>* ids;
    const std::vector<Point>* where;
    std::size_t* moved;
    static const char* name() { return "lock-check"; }
    static MeshStage completes() { return MeshStage::final; }
    static bool is_prefix() { return false; }
    template <class State>
    void run(State& s, StageReport&) const {
        // a fixed feature vertex (corner) must not move; a sliding one (chain node) must still be on its curve
        *moved = 0;
        for (std::size_t i = 0; i < ids->size(); ++i) {
            const Index v = (*ids)[i];
            if (!s.feature_slide.slides(v)) *moved += s.mesh.points[v] != (*where)[i] ? 1 : 0;
            else *moved += closest_point_on_polyline(s.mesh.points[v], s.feature_slide.curve(s.feature_slide.curve_of(v))).distance > 1e-9 ? 1 : 0;
        }
    }
};
}  // namespace

TEST_CASE("feature-lock stage: features placed before the smoothing stay on their curves (corners where they are) through it") {
    MeshOptions o = box_options();
    o.features.mode = MeshOptions::Features::Mode::detect;
    std::vector<Index> ids;
    std::vector<Point> where;
    std::size_t moved = 99;
    Pipeline<CubeCell, IndexStage, TreeStage, ConformStage<TwoRefinement>, CoreStage, BufferStage, FeatureLockStage, LockProbe,
             SmoothStage, LockCheck, SnapStage, FeatureStage, InteriorSmoothStage>
        p{IndexStage{}, TreeStage{}, ConformStage<TwoRefinement>{}, CoreStage{}, BufferStage{}, FeatureLockStage{},
          LockProbe{&ids, &where}, SmoothStage{}, LockCheck{&ids, &where, &moved}, SnapStage{}, FeatureStage{}, InteriorSmoothStage{}};
    const MeshResult r = p.run(turned_box(), o);
    REQUIRE(r.report.ok);
    MESSAGE("turned box: " << ids.size() << " feature vertices locked for the smoothing, min SJ " << r.report.quality.min
                           << ", " << r.report.features.curves_within_tolerance << "/12 curves within 0.2%");
    CHECK(ids.size() > 20);  // corners and chain nodes reached their curve before the smoothing
    CHECK(moved == 0);       // and the smoothing left them there (chain nodes: on their curve)
    CHECK(r.report.quality.below_0 == 0);
    CHECK(r.report.valid);
    // every locked vertex is on the surface's edges: at distance 0 from the input box's feature curves
    const FeatureSet fs = detect_features(turned_box());
    for (std::size_t i = 0; i < ids.size(); ++i) {
        double d = std::numeric_limits<double>::infinity();
        for (const FeatureCurve& c : fs.curves) d = std::min(d, closest_point_on_polyline(r.mesh.points[ids[i]], c.points).distance);
        CHECK(d <= 1e-9);
    }
    // sliding chain nodes (features.slide): the corners stay, the chain nodes end on their curves, valid mesh
    {
        MeshOptions os = o;
        os.features.slide = true;
        std::size_t moved_slide = 99;
        Pipeline<CubeCell, IndexStage, TreeStage, ConformStage<TwoRefinement>, CoreStage, BufferStage, FeatureLockStage, LockProbe,
                 SmoothStage, LockCheck, SnapStage, FeatureStage>
            ps{IndexStage{}, TreeStage{}, ConformStage<TwoRefinement>{}, CoreStage{}, BufferStage{}, FeatureLockStage{},
               LockProbe{&ids, &where}, SmoothStage{}, LockCheck{&ids, &where, &moved_slide}, SnapStage{}, FeatureStage{}};
        const MeshResult rs = ps.run(turned_box(), os);
        REQUIRE(rs.report.ok);
        MESSAGE("turned box, sliding: min SJ " << rs.report.quality.min << ", " << rs.report.features.curves_within_tolerance
                                               << "/12 curves within 0.2%");
        CHECK(ids.size() > 20);
        CHECK(moved_slide == 0);
        CHECK(rs.report.quality.below_0 == 0);
        CHECK(rs.report.valid);
        CHECK(rs.report.features.curves_preserved == 12);
        // feature pillowing of the hexes the sliding chains hold (threshold raised so that some are pillowed on
        // this small mesh): more hexes, the chain nodes still on their curves, the corners where they were, valid
        MeshOptions op = os;
        op.features.pillow_below = 0.95;
        op.features.release_below = 0;
        std::size_t moved_pillow = 99;
        Pipeline<CubeCell, IndexStage, TreeStage, ConformStage<TwoRefinement>, CoreStage, BufferStage, FeatureLockStage, LockProbe,
                 SmoothStage, LockCheck, SnapStage, FeatureStage>
            pp{IndexStage{}, TreeStage{}, ConformStage<TwoRefinement>{}, CoreStage{}, BufferStage{}, FeatureLockStage{},
               LockProbe{&ids, &where}, SmoothStage{}, LockCheck{&ids, &where, &moved_pillow}, SnapStage{}, FeatureStage{}};
        const MeshResult rp2 = pp.run(turned_box(), op);
        const MeshResult rp = mesh(turned_box(), op);  // the default pipeline: same stages but the interior smoothing
        REQUIRE(rp2.report.ok);
        bool pillowed = false;
        for (const auto& st : rp2.report.stages)
            pillowed |= st.name == std::string("smooth") && st.message.find("feature pillow of") != std::string::npos &&
                        st.message.find("undone") == std::string::npos;
        MESSAGE("turned box, sliding, pillow below 0.95: " << rp2.mesh.hexes.size() << " hexes (" << rs.mesh.hexes.size()
                                                           << " without), min SJ " << rp2.report.quality.min << ", "
                                                           << rp2.report.features.curves_within_tolerance << "/12 curves within 0.2%");
        CHECK(pillowed);
        CHECK(rp2.mesh.hexes.size() > rs.mesh.hexes.size());
        CHECK(rp.mesh.hexes.size() == rp2.mesh.hexes.size());
        CHECK(moved_pillow == 0);
        CHECK(rp2.report.quality.below_0 == 0);
        CHECK(rp2.report.valid);
        CHECK(rp2.report.features.curves_preserved == 12);
    }
    // the default pipeline runs the same stages
    const MeshResult d = mesh(turned_box(), o);
    bool has_lock = false;
    for (const auto& st : d.report.stages) has_lock |= st.name == std::string("feature-lock");
    CHECK(has_lock);
    CHECK(d.mesh.points == r.mesh.points);
}

TEST_CASE("feature-lock stage does nothing with features off, smoothing off or features.lock off") {
    MeshOptions o = box_options();
    const MeshResult r = mesh(turned_box(), o);
    for (const auto& st : r.report.stages)
        if (st.name == std::string("feature-lock")) CHECK(st.message == "off");
    o.features.mode = MeshOptions::Features::Mode::detect;
    o.smoothing = false;
    const MeshResult n = mesh(turned_box(), o);
    for (const auto& st : n.report.stages)
        if (st.name == std::string("feature-lock")) CHECK(st.message == "off");
    // lock off: only the final stage places the features, still a valid mesh with every curve chained
    o.smoothing = true;
    o.features.lock = false;
    const MeshResult u = mesh(turned_box(), o);
    bool seen = false;
    for (const auto& st : u.report.stages)
        if (st.name == std::string("feature-lock")) {
            CHECK(st.message == "off");
            seen = true;
        }
    CHECK(seen);
    CHECK(u.report.valid);
    CHECK(u.report.features.curves_preserved == 12);
}

TEST_CASE("preserve_features: a U-shaped curve whose ends are close is followed, not short-cut") {
    // hex grid [0,12]x[0,12]x[0,1], unit cells; the U lies on the top face: legs x = 4 and x = 6 from y = 2 to
    // y = 8, a half circle of radius 1 around (5, 8) on top; its ends (4,2) and (6,2) are two cells apart
    HexMesh m;
    const int n = 12;
    auto pid = [&](int i, int j, int k) { return static_cast<Index>((k * (n + 1) + j) * (n + 1) + i); };
    for (int k = 0; k <= 1; ++k)
        for (int j = 0; j <= n; ++j)
            for (int i = 0; i <= n; ++i) m.points.push_back(Point(i, j, k));
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i)
            m.hexes.push_back({pid(i, j, 0), pid(i + 1, j, 0), pid(i + 1, j + 1, 0), pid(i, j + 1, 0), pid(i, j, 1),
                               pid(i + 1, j, 1), pid(i + 1, j + 1, 1), pid(i, j + 1, 1)});
    SurfaceMesh s = box_surface(n, n, 1);
    FeatureSet fs;
    FeatureCurve c;
    std::vector<Point> u;
    for (int j = 2; j <= 8; ++j) u.push_back(Point(4, j, 1));
    for (int a = 1; a < 6; ++a) u.push_back(Point(5 - std::cos(a * M_PI / 6), 8 + std::sin(a * M_PI / 6), 1));
    for (int j = 8; j >= 2; --j) u.push_back(Point(6, j, 1));
    for (const Point& p : u) {
        c.vertices.push_back(static_cast<Index>(s.points.size()));
        s.points.push_back(p);  // unreferenced surface points: the curve's vertex ids
    }
    c.points = u;
    fs.curves.push_back(c);
    fs.corners = {c.vertices.front(), c.vertices.back()};
    fs.triangle_patch.assign(s.triangles.size(), 0);
    const SurfaceIndex index(s);
    auto run = [&](double spacing) {
        HexMesh mm = m;
        PreserveOptions po;
        po.improve = false;
        po.waypoint_spacing = spacing;
        po.threads = 1;
        return preserve_features(mm, index, fs, po);
    };
    const FeatureReport with = run(4.0), without = run(0.0);
    REQUIRE(with.chains.size() == 1);
    CHECK(with.chains[0].preserved);
    CHECK(with.corners_matched == 2);
    MESSAGE("U curve: path distance " << with.chains[0].target_hausdorff << " with waypoints, "
                                      << without.chains[0].target_hausdorff << " without");
    CHECK(with.chains[0].target_hausdorff < 0.3);    // the chain follows the U (cells are 1 wide)
    CHECK(with.chains[0].nodes.size() >= 14);
    CHECK(without.chains[0].target_hausdorff > 1.0);  // the ends alone take the short way across
    CHECK(with.inverted_after == 0);
}
