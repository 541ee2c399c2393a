#include <doctest/doctest.h>

#include <hexgen/io/read_surface.hpp>
#include <hexgen/pipeline/builtin_surface.hpp>
#include <hexgen/pipeline/mesh.hpp>
#include <hexgen/pipeline/picture.hpp>

#include <array>
#include <map>

#include "test_support.hpp"

using namespace hexgen;

namespace {
/// The quad v0 v1 v2 v3 as two triangles, counter-clockwise seen from outside when `outward`, reversed otherwise.
void add_quad(SurfaceMesh& s, Index v0, Index v1, Index v2, Index v3, bool outward) {
    if (outward) {
        s.triangles.push_back({v0, v1, v2});
        s.triangles.push_back({v0, v2, v3});
    } else {
        s.triangles.push_back({v0, v2, v1});
        s.triangles.push_back({v0, v3, v2});
    }
}
double signed_volume(const SurfaceMesh& s) {
    double v = 0;
    for (const Tri& t : s.triangles) v += s.points[t[0]].dot(s.points[t[1]].cross(s.points[t[2]])) / 6.0;
    return v;
}
}  // namespace

TEST_CASE("builtin surfaces are closed, outward and have the expected genus") {
    for (auto shape : {BuiltinShape::bumpy_torus, BuiltinShape::blob, BuiltinShape::sphere}) {
        const SurfaceMesh s = builtin_surface({.shape = shape, .resolution = 16});
        const SurfaceTopology t = surface_topology(s);
        CHECK(t.manifold);
        CHECK(t.components == 1);
        CHECK(t.euler_total() == (shape == BuiltinShape::bumpy_torus ? 0 : 2));
        CHECK(signed_volume(s) > 0);
    }
    CHECK_THROWS_AS(builtin_surface({.resolution = 1}), Error);
}

TEST_CASE("mesh() on the builtin torus: valid, conforming, same topology, close to the surface") {
    const SurfaceMesh s = builtin_surface({.resolution = 32});
    MeshOptions o;
    o.size = 0.03;
    o.threads = 2;
    const MeshResult r = mesh(s, o);
    const MeshReport& rep = r.report;
    INFO(summary_text(rep));
    CHECK(rep.ok);
    CHECK(r.mesh.num_hexes() > 1000);
    CHECK(rep.valid);
    CHECK(rep.conforming);
    CHECK(rep.topology_matches);
    CHECK(rep.output_topology.euler_total() == 0);
    CHECK(rep.fidelity.computed);
    // target is 1% of the diagonal: with the uniform surface band the torus (no thin part, no sharp edge)
    // reaches it (measured 0.54% at the default size 0.02)
    MESSAGE("hausdorff_relative " << rep.fidelity.hausdorff_relative);
    CHECK(rep.fidelity.hausdorff_relative < 0.012);
    CHECK(rep.fidelity.mean_distance_relative < 0.001);
    CHECK(rep.fidelity.relative_volume_difference < 0.05);
    CHECK(rep.quality.below_0 == 0);
    CHECK(rep.stages.size() >= 7);
    for (const auto& st : rep.stages) CHECK(st.ok);
    const std::string js = to_json(rep);
    CHECK(js.find("\"hausdorff_relative\"") != std::string::npos);
    CHECK(js.find("\"stages\"") != std::string::npos);
}

TEST_CASE("stop_after gives the intermediate meshes") {
    const SurfaceMesh s = builtin_surface({.shape = BuiltinShape::sphere, .resolution = 12});
    MeshOptions o;
    o.size = 0.06;
    o.threads = 2;
    std::size_t prev = 0;
    for (MeshStage st : {MeshStage::tree, MeshStage::conform, MeshStage::core}) {
        o.stop_after = st;
        const MeshResult r = mesh(s, o);
        CAPTURE(to_string(st));
        CHECK(r.report.ok);
        CHECK(r.mesh.num_hexes() > 0);
        if (st == MeshStage::core) CHECK(r.mesh.num_hexes() < prev);
        prev = r.mesh.hexes.size();
    }
}

TEST_CASE("a surface thinner than the cells is a clear error") {
    SurfaceMesh s = builtin_surface({.shape = BuiltinShape::sphere, .resolution = 8});
    for (auto& p : s.points) p.z() *= 1e-3;  // a flat pancake
    MeshOptions o;
    o.size = 0.1;
    o.threads = 2;
    const MeshResult r = try_mesh(s, o);
    CHECK_FALSE(r.report.ok);
    CHECK(r.report.message.find("inside") != std::string::npos);
    CHECK(r.mesh.hexes.empty());
    CHECK_THROWS_AS(mesh(s, o), Error);
}

TEST_CASE("picture: an SVG with one polygon per cut hex and the histogram") {
    const SurfaceMesh s = builtin_surface({.shape = BuiltinShape::sphere, .resolution = 12});
    MeshOptions o;
    o.size = 0.08;
    o.threads = 2;
    const MeshResult r = mesh(s, o);
    PictureOptions along_z;
    along_z.axis = 2;
    const std::string svg = picture_svg(r.mesh, along_z);
    CHECK(svg.rfind("<?xml", 0) == 0);
    CHECK(svg.find("</svg>") != std::string::npos);
    std::size_t polys = 0;
    for (std::size_t p = svg.find("<polygon"); p != std::string::npos; p = svg.find("<polygon", p + 1)) ++polys;
    CHECK(polys > 20);
    const auto path = hexgen_test::tmp_file("section.svg");
    PictureOptions along_x;
    along_x.axis = 0;
    write_picture(r.mesh, path, along_x);
    CHECK(std::filesystem::file_size(path) > 1000);
    CHECK_FALSE(std::filesystem::exists(path.string() + ".tmp"));
}

namespace {
/// Closed outward box surface [lo, hi], k x k quads (two triangles each) per face, welded.
SurfaceMesh slab_surface(Point lo, Point hi, int k) {
    SurfaceMesh s;
    auto coord = [&](int axis, int i) { return i == 0 ? lo[axis] : i == k ? hi[axis] : lo[axis] + (hi[axis] - lo[axis]) * i / k; };
    std::map<std::array<double, 3>, Index> ids;
    auto vid = [&](const Point& p) {
        auto [it, fresh] = ids.emplace(std::array<double, 3>{p.x(), p.y(), p.z()}, static_cast<Index>(s.points.size()));
        if (fresh) s.points.push_back(p);
        return it->second;
    };
    for (int a = 0; a < 3; ++a)
        for (int side = 0; side < 2; ++side) {
            const int b = (a + 1) % 3, c = (a + 2) % 3;
            auto P = [&](int i, int j) {
                Point p;
                p[a] = side ? hi[a] : lo[a];
                p[b] = coord(b, i);
                p[c] = coord(c, j);
                return vid(p);
            };
            for (int j = 0; j < k; ++j)
                for (int i = 0; i < k; ++i) {
                    const Index v0 = P(i, j), v1 = P(i + 1, j), v2 = P(i + 1, j + 1), v3 = P(i, j + 1);
                    add_quad(s, v0, v1, v2, v3, side != 0);
                }
        }
    return s;
}
}  // namespace

TEST_CASE("thin-part sizing: a slab under three finest cells thick gets a core and keeps its topology") {
    // 1 x 1 x 0.12 at size 0.05 (finest edge 0.044 after rounding to a level): 2.7 cells across the slab,
    // no core without the thin-part sizing; one extra level (the default bound) gives 5.5
    const SurfaceMesh s = slab_surface(Point(0, 0, 0), Point(1, 1, 0.12), 8);
    MeshOptions o;
    o.size = 0.05;
    o.threads = 2;
    o.thin_parts = false;
    o.clearance = 0.5;  // the paper's clearance: no core in 2.7 cells
    const MeshResult off = try_mesh(s, o);
    CHECK_FALSE(off.report.ok);
    o.clearance = -1;  // the octree's own (0.2): a core, valid, without the thin-part sizing
    const MeshResult near = try_mesh(s, o);
    CHECK(near.report.ok);
    CHECK(near.report.valid);
    CHECK(near.report.topology_matches);
    o.thin_parts = true;
    const MeshResult r = try_mesh(s, o);
    INFO(summary_text(r.report));
    REQUIRE(r.report.ok);
    CHECK(r.report.thin_triangles > 0);
    CHECK(r.report.min_thickness == doctest::Approx(0.12).epsilon(1e-3));
    CHECK(r.report.thin_extra_levels == 1);
    CHECK(r.report.valid);
    CHECK(r.report.topology_matches);
    CHECK(r.report.quality.below_0 == 0);
    // measured 0.64% on the unsmoothed core, 1.36% with the octree core boundary smoothing (default since
    // 2026-12-22): the slab's rim corners (README "Known gaps"); 0.90% at the octree clearance 0.2
    CHECK(r.report.fidelity.hausdorff_relative < 0.015);
    MESSAGE("slab: " << r.mesh.num_hexes() << " hexes, Hausdorff " << r.report.fidelity.hausdorff_relative);
}

TEST_CASE("part.off keeps its thin-part mesh: no boundary sheets touch after the snap") {
    // before the contact separation the thin-part mesh had 25 hanging nodes (two staircase layers of the
    // core snapped onto one concave crease) and the pipeline fell back to the coarse mesh (Hausdorff 10.6%)
    const std::string path = std::string(HEXGEN_DATA_DIR) + "/part.off";
    if (!std::filesystem::exists(path)) return;
    const SurfaceMesh s = read_surface(path);
    MeshOptions o;
    o.threads = 2;
    const MeshResult r = try_mesh(s, o);
    INFO(summary_text(r.report));
    REQUIRE(r.report.ok);
    CHECK(r.report.thin_extra_levels == 1);  // no fallback
    CHECK(r.report.valid);
    CHECK(r.report.quality.below_0 == 0);
    CHECK(r.report.fidelity.hausdorff_relative < 0.02);  // measured 1.33%
}

namespace {
/// Closed outward surface of a union of cells of the tensor grid breaks[0] x breaks[1] x breaks[2]
/// (filled(i, j, k)), each exposed cell face split into m x m quads of two triangles, welded.
template <class Filled>
SurfaceMesh voxel_surface(const std::array<std::vector<double>, 3>& breaks, Filled filled, int m) {
    SurfaceMesh s;
    std::map<std::array<double, 3>, Index> ids;
    auto vid = [&](const Point& p) {
        auto [it, fresh] = ids.emplace(std::array<double, 3>{p.x(), p.y(), p.z()}, static_cast<Index>(s.points.size()));
        if (fresh) s.points.push_back(p);
        return it->second;
    };
    const std::array<int, 3> n{int(breaks[0].size()) - 1, int(breaks[1].size()) - 1, int(breaks[2].size()) - 1};
    auto in = [&](std::array<int, 3> c) {
        for (int a = 0; a < 3; ++a)
            if (c[a] < 0 || c[a] >= n[a]) return false;
        return bool(filled(c[0], c[1], c[2]));
    };
    for (int i = 0; i < n[0]; ++i)
        for (int j = 0; j < n[1]; ++j)
            for (int k = 0; k < n[2]; ++k) {
                const std::array<int, 3> c{i, j, k};
                if (!in(c)) continue;
                for (int a = 0; a < 3; ++a)
                    for (int side = 0; side < 2; ++side) {
                        std::array<int, 3> d = c;
                        d[a] += side ? 1 : -1;
                        if (in(d)) continue;
                        const int b = (a + 1) % 3, e = (a + 2) % 3;
                        auto coord = [&](int axis, int t) {
                            const double lo = breaks[axis][c[axis]], hi = breaks[axis][c[axis] + 1];
                            return t == 0 ? lo : t == m ? hi : lo + (hi - lo) * t / m;
                        };
                        auto P = [&](int u, int v) {
                            Point p;
                            p[a] = breaks[a][c[a] + side];
                            p[b] = coord(b, u);
                            p[e] = coord(e, v);
                            return vid(p);
                        };
                        for (int v = 0; v < m; ++v)
                            for (int u = 0; u < m; ++u) {
                                const Index v0 = P(u, v), v1 = P(u + 1, v), v2 = P(u + 1, v + 1), v3 = P(u, v + 1);
                                add_quad(s, v0, v1, v2, v3, side != 0);
                            }
                    }
            }
    return s;
}
}  // namespace

TEST_CASE("topology retry: a hole behind a thin wall stays a hole (the core is built again, refined where it missed)") {
    // a 1 x 1 x 0.3 plate with a square hole; the wall between the hole and the plate's edge is 0.07 thick:
    // 1.3 finest cells at size 0.08 with the one thin-part level the default allows, so its core is cleared
    // away and the hole opens to the outside (core chi 2 against the input's 0); refined around the wall's
    // surface (the samples the core missed) or one level finer everywhere (2.7 cells) keeps it
    const double wall = 0.07;
    const SurfaceMesh s = voxel_surface({std::vector<double>{0, 0.3, 0.7, 1}, std::vector<double>{0, wall, 0.6, 1},
                                         std::vector<double>{0, 0.3}},
                                        [](int i, int j, int) { return !(i == 1 && j == 1); }, 4);
    REQUIRE(surface_topology(s).manifold);
    REQUIRE(surface_topology(s).euler_total() == 0);
    MeshOptions o;
    o.size = 0.08;
    o.threads = 2;
    o.smoothing = false;  // the topology is decided before the smoothing
    o.clearance = 0.5;    // the paper's: no clearance attempt (the retry's first) before the refined ones
    o.topology_levels = 0;
    const MeshResult off = try_mesh(s, o);
    INFO(summary_text(off.report));
    REQUIRE(off.report.ok);
    CHECK(off.report.thin_extra_levels == 1);
    CHECK(off.report.core_topology.euler_total() != 0);
    CHECK_FALSE(off.report.topology_matches);
    CHECK(off.report.topology_attempts.empty());
    o.topology_levels = 1;
    const MeshResult r = try_mesh(s, o);
    INFO(summary_text(r.report));
    REQUIRE(r.report.ok);
    CHECK(r.report.topology_extra_levels == 1);
    CHECK(r.report.thin_extra_levels == 2);
    CHECK(r.report.core_topology.euler_total() == 0);
    CHECK(r.report.topology_matches);
    CHECK(r.report.valid);
    CHECK(r.report.quality.below_0 == 0);
    CHECK(!r.report.warnings.empty());
    // the attempts: the first core mismatched and was not meshed on (no buffer, no smoothing), the band kept
    REQUIRE(r.report.topology_attempts.size() == 2);
    CHECK(r.report.topology_attempts[0].kind == "first");
    CHECK(r.report.topology_attempts[0].outcome == "core mismatch");
    CHECK_FALSE(r.report.topology_attempts[0].meshed);
    CHECK(r.report.topology_attempts[0].core_euler == off.report.core_topology.euler_total());
    CHECK(r.report.topology_attempts[1].kind == "band");
    CHECK(r.report.topology_attempts[1].outcome == "kept");
    CHECK(r.report.topology_attempts[1].core_matches);
    CHECK(r.report.topology_attempts[1].meshed);
    CHECK(r.report.topology_attempts[1].final_euler == 0);
    CHECK(r.report.topology_attempts[1].cells > r.report.topology_attempts[0].cells);
    // local attempts first: the tree refined around the samples the core missed (the thin wall). Measured: the
    // local core keeps chi 2 (16,314 leaves): the wall's ends lie within reach of the plate's core and are not
    // refined, so the wall's core does not join the plate's; the band attempt after it is kept
    MeshOptions ol = o;
    ol.topology_miss_reach = 2.5;
    const MeshResult l = try_mesh(s, ol);
    INFO(summary_text(l.report));
    REQUIRE(l.report.ok);
    CHECK(l.report.topology_matches);
    CHECK(l.report.valid);
    REQUIRE(l.report.topology_attempts.size() >= 2);
    CHECK(l.report.topology_attempts[1].kind == "local");
    CHECK(l.report.topology_attempts[1].refine_points > 0);
    CHECK(l.report.topology_attempts[1].miss_distance > 2.5 * off.report.finest_size);
    CHECK(l.report.topology_attempts.back().outcome == "kept");
    CHECK(l.report.topology_local_levels + l.report.topology_extra_levels == 1);
    if (l.report.topology_local_levels == 1) CHECK(l.mesh.num_hexes() < r.mesh.num_hexes());
    // a budget every attempt's tree exceeds: the first mesh is kept, meshed on from its core
    o.topology_max_cells = 2000;
    const MeshResult b = try_mesh(s, o);
    CHECK(b.report.ok);
    CHECK(b.report.topology_extra_levels == 0);
    CHECK(b.report.topology_local_levels == 0);
    CHECK(b.report.thin_extra_levels == 1);
    CHECK(b.mesh.num_hexes() == off.mesh.num_hexes());
    REQUIRE(b.report.topology_attempts.size() == 3);
    CHECK(b.report.topology_attempts[0].outcome == "kept (no attempt matched)");
    CHECK(b.report.topology_attempts[0].meshed);
    CHECK(b.report.topology_attempts[1].outcome.rfind("over budget", 0) == 0);
    CHECK(b.report.topology_attempts[2].kind == "restore");
    CHECK(b.report.topology_attempts[2].restore);
    CHECK(b.report.topology_attempts[2].outcome.rfind("over budget", 0) == 0);
    // the restoration alone (no retry): the core is cleared again with the topology restoration and kept only
    // when it is at least as close to the input's topology as the plain one
    MeshOptions orr = o;
    orr.topology_max_cells = 1'000'000;
    orr.topology_levels = 0;
    orr.topology_restore = true;
    orr.stop_after = MeshStage::core;
    const MeshResult rr = try_mesh(s, orr);
    INFO(summary_text(rr.report));
    REQUIRE(rr.report.ok);
    CHECK(rr.report.core_euler_plain == off.report.core_topology.euler_total());
    CHECK(std::abs(rr.report.core_topology.euler_total()) <= std::abs(off.report.core_topology.euler_total()));
    CHECK(rr.report.core_topology.closed);
    CHECK(rr.report.core_topology.manifold);
    if (rr.report.core_restored) CHECK(rr.report.buffer_zone.restored_kept > 0);
    else CHECK(rr.mesh.num_hexes() == off.report.buffer_zone.core_hexes);
}

TEST_CASE("topology retry: below the paper's clearance, the paper's is tried first") {
    const double wall = 0.07;  // the plate of the test above
    const SurfaceMesh s = voxel_surface({std::vector<double>{0, 0.3, 0.7, 1}, std::vector<double>{0, wall, 0.6, 1},
                                         std::vector<double>{0, 0.3}},
                                        [](int i, int j, int) { return !(i == 1 && j == 1); }, 4);
    MeshOptions o;
    o.size = 0.08;
    o.threads = 2;
    o.smoothing = false;
    o.clearance = 0.2;
    const MeshResult r = try_mesh(s, o);
    INFO(summary_text(r.report));
    REQUIRE(r.report.ok);
    CHECK(r.report.topology_matches);
    if (!r.report.topology_attempts.empty()) {  // the first core mismatched: the paper's clearance next
        REQUIRE(r.report.topology_attempts.size() >= 2);
        CHECK(r.report.topology_attempts[1].kind == "clearance");
    }
    o.clearance = 0.5;  // at the paper's: no such attempt
    const MeshResult p = try_mesh(s, o);
    for (const auto& a : p.report.topology_attempts) CHECK(a.kind != "clearance");
}

TEST_CASE("thin_min_levels: the whole band that many levels finer, with or without thin parts") {
    const SurfaceMesh s = slab_surface(Point(0, 0, 0), Point(1, 1, 1), 4);
    MeshOptions o;
    o.size = 0.1;
    o.threads = 2;
    o.stop_after = MeshStage::tree;
    const MeshResult a = try_mesh(s, o);
    REQUIRE(a.report.ok);
    CHECK(a.report.thin_extra_levels == 0);
    o.thin_min_levels = 1;
    const MeshResult b = try_mesh(s, o);
    REQUIRE(b.report.ok);
    CHECK(b.report.thin_extra_levels == 1);
    CHECK(b.report.finest_level == a.report.finest_level + 1);
    CHECK(b.mesh.num_hexes() > 2 * a.mesh.num_hexes());
}


namespace {
/// Fraction of the boundary vertices where the sum of the corner normals of their boundary quads is not
/// positive against every one of them (a buffer hex blended along it folds).
double not_visible_fraction(const HexMesh& m) {
    std::map<Index, std::vector<Vec3>> normals;
    for (const BoundaryQuad& q : m.boundary)
        for (int k = 0; k < 4; ++k) {
            const Point& p = m.points[q.nodes[k]];
            const Vec3 n = (m.points[q.nodes[(k + 1) % 4]] - p).cross(m.points[q.nodes[(k + 3) % 4]] - p);
            normals[q.nodes[k]].push_back(n.normalized());
        }
    Index bad = 0;
    for (const auto& [v, ns] : normals) {
        Vec3 s = Vec3::Zero();
        for (const Vec3& n : ns) s += n;
        bool ok = true;
        for (const Vec3& n : ns) ok = ok && s.dot(n) > 0;
        bad += !ok;
    }
    return normals.empty() ? 1.0 : double(bad) / double(normals.size());
}
}  // namespace

TEST_CASE("RD core: the smoothed core boundary is visible from outside, the RD mesh valid") {
    const SurfaceMesh s = builtin_surface({.shape = BuiltinShape::sphere, .resolution = 24});
    MeshOptions o;
    o.tree = TreeKind::rd;
    o.size = 0.08;
    o.threads = 2;
    o.stop_after = MeshStage::core;
    Pipeline<RhombicCell, IndexStage, TreeStage, ConformStage<TwoRefinement>, CoreStage> raw{
        IndexStage{}, TreeStage{}, ConformStage<TwoRefinement>{}, CoreStage{.smooth_rd = {.rounds = 0}}};
    const MeshResult a = raw.run(s, o);
    const MeshResult b = try_mesh(s, o);
    REQUIRE(a.report.ok);
    REQUIRE(b.report.ok);
    CHECK(a.mesh.num_hexes() == b.mesh.num_hexes());
    CHECK(b.report.core_topology.euler_total() == 2);
    const double fa = not_visible_fraction(a.mesh), fb = not_visible_fraction(b.mesh);
    MESSAGE("RD core boundary not visible: " << fa << " raw, " << fb << " smoothed");  // sphere.off: 39.9% -> 0.1%
    CHECK(fa > 0.1);
    CHECK(fb < 0.25 * fa);
    CHECK(b.report.quality.below_0 == 0);
    o.stop_after = MeshStage::final;
    const MeshResult f = try_mesh(s, o);
    INFO(summary_text(f.report));
    REQUIRE(f.report.ok);
    CHECK(f.report.valid);
    CHECK(f.report.topology_matches);
    CHECK(f.report.quality.below_0 == 0);
    // the interior stage's shape smoothing (RD tree only) ran; on this 197-hex mesh it is undone or kept, the
    // minimum never lower (tests/quality/test_shape_smooth.cpp checks the guard)
    std::string interior;
    for (const StageReport& st : f.report.stages)
        if (st.name == "interior-smooth") interior = st.message;
    INFO(interior);
    CHECK(interior.find("shape ") != std::string::npos);  // after the boundary max-min part, when that ran
    CHECK((interior.find("(kept)") != std::string::npos || interior.find("(undone") != std::string::npos));
}

TEST_CASE("clearance: a smaller factor keeps more core next to the surface; the octree default is CoreStage's") {
    const SurfaceMesh s = builtin_surface({.shape = BuiltinShape::sphere, .resolution = 12});
    MeshOptions o;
    o.size = 0.06;
    o.threads = 2;
    o.stop_after = MeshStage::core;
    const MeshResult d = mesh(s, o);
    o.clearance = CoreStage{}.eps_octree;
    const MeshResult same = mesh(s, o);
    o.clearance = 0.5;  // the paper's
    const MeshResult paper = mesh(s, o);
    o.clearance = 0.1;
    const MeshResult close = mesh(s, o);
    REQUIRE(d.report.ok);
    REQUIRE(paper.report.ok);
    REQUIRE(close.report.ok);
    CHECK(same.mesh.num_hexes() == d.mesh.num_hexes());
    CHECK(paper.mesh.num_hexes() < d.mesh.num_hexes());
    CHECK(d.mesh.num_hexes() < close.mesh.num_hexes());
    // the whole pipeline at the default clearance: valid, same topology
    o.clearance = -1;
    o.stop_after = MeshStage::final;
    const MeshResult f = mesh(s, o);
    CHECK(f.report.ok);
    CHECK(f.report.valid);
    CHECK(f.report.topology_matches);
}

TEST_CASE("RD tree: MeshOptions::clearance reaches the RD core, whose default stays the paper's 0.5") {
    // the octree's own clearance (CoreStage::eps_octree) is not used for RD cores: measured on the RD sweep
    // (README "--tree rd"), 0.2 lowers the minimum on sphere and tetrahedron
    const SurfaceMesh s = builtin_surface({.shape = BuiltinShape::sphere, .resolution = 16});
    MeshOptions o;
    o.tree = TreeKind::rd;
    o.size = 0.1;
    o.threads = 2;
    o.stop_after = MeshStage::core;
    const MeshResult d = mesh(s, o);
    o.clearance = BufferZoneOptions{}.eps_factor;
    const MeshResult paper = mesh(s, o);
    o.clearance = 0.2;
    const MeshResult close = mesh(s, o);
    REQUIRE(d.report.ok);
    REQUIRE(paper.report.ok);
    REQUIRE(close.report.ok);
    CHECK(BufferZoneOptions{}.eps_factor == 0.5);
    CHECK(d.mesh.num_hexes() == paper.mesh.num_hexes());
    CHECK(d.mesh.num_hexes() < close.mesh.num_hexes());
    CHECK(close.report.core_topology.euler_total() == 2);
    CHECK(close.report.quality.below_0 == 0);
}

TEST_CASE("sharp_levels: finer cells at sharp corners and creases only") {
    SurfaceMesh tet;
    tet.points = {Point(0, 0, 0), Point(1, 0, 0), Point(0, 1, 0), Point(0, 0, 1)};
    tet.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
    MeshOptions o;
    o.size = 0.1;
    o.threads = 2;
    o.stop_after = MeshStage::tree;
    const MeshResult a = mesh(tet, o);
    o.sharp_levels = 1;
    const MeshResult b = mesh(tet, o);
    REQUIRE(a.report.ok);
    REQUIRE(b.report.ok);
    CHECK(a.report.sharp_points == 0);
    CHECK(b.report.sharp_points > 4);
    CHECK(b.mesh.num_hexes() > a.mesh.num_hexes());
    // a smooth surface has no sharp feature: the same tree
    const SurfaceMesh sph = builtin_surface({.shape = BuiltinShape::sphere, .resolution = 12});
    o.sharp_levels = 0;
    const MeshResult c = mesh(sph, o);
    o.sharp_levels = 2;
    const MeshResult d = mesh(sph, o);
    CHECK(d.report.sharp_points == 0);
    CHECK(c.mesh.num_hexes() == d.mesh.num_hexes());
}
