// Tests of quality/scaled_jacobian.hpp, quality/hex_metrics.hpp and quality/quality_summary.hpp:
// known values, degenerate handling, summary statistics, determinism, and agreement with VTK's
// vtkMeshQuality (Verdict) on randomly perturbed hexes.
#include <doctest/doctest.h>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <hexgen/quality/hex_metrics.hpp>
#include <hexgen/quality/quality_summary.hpp>
#include <hexgen/quality/scaled_jacobian.hpp>

#include "test_support.hpp"

using namespace hexgen;

namespace {
std::array<Point, 8> unit_cube() {
    std::array<Point, 8> c;
    for (int i = 0; i < 8; ++i)
        c[i] = Point(hex_topology::corner_coords[i][0], hex_topology::corner_coords[i][1], hex_topology::corner_coords[i][2]);
    return c;
}
/// The parallelepiped spanned by a, b, c from the origin.
std::array<Point, 8> parallelepiped(const Vec3& a, const Vec3& b, const Vec3& c) {
    std::array<Point, 8> r;
    for (int i = 0; i < 8; ++i) {
        const auto& k = hex_topology::corner_coords[i];
        r[i] = k[0] * a + k[1] * b + k[2] * c;
    }
    return r;
}
HexMesh mesh_of(const std::vector<std::array<Point, 8>>& hexes) {
    HexMesh m;
    for (const auto& h : hexes) {
        Hex ids;
        for (int i = 0; i < 8; ++i) {
            ids[i] = m.num_points();
            m.points.push_back(h[i]);
        }
        m.hexes.push_back(ids);
    }
    return m;
}
std::vector<std::array<Point, 8>> random_hexes(int n, double amplitude, unsigned seed, bool anisotropic = true) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-amplitude, amplitude);
    std::vector<std::array<Point, 8>> r;
    for (int k = 0; k < n; ++k) {
        auto c = unit_cube();
        const Vec3 scale = anisotropic ? Vec3(0.5 + (u(rng) + amplitude), 1.0, 2.0 + u(rng)) : Vec3(1, 1, 1);
        for (Point& p : c) p = Point(p.x() * scale.x(), p.y() * scale.y(), p.z() * scale.z()) + Point(u(rng), u(rng), u(rng));
        r.push_back(c);
    }
    return r;
}
}  // namespace

TEST_CASE("scaled Jacobian, edge ratio and volume of known hexes") {
    const auto cube = unit_cube();
    CHECK(scaled_jacobian(cube) == doctest::Approx(1.0).epsilon(1e-15));
    CHECK(hex_edge_ratio(cube) == doctest::Approx(1.0));
    CHECK(hex_volume(cube) == doctest::Approx(1.0).epsilon(1e-15));
    CHECK_FALSE(hex_jacobian(cube).degenerate);

    // box: orthogonal edges keep the scaled Jacobian at 1, the edge ratio is longest / shortest
    const auto box = parallelepiped({3, 0, 0}, {0, 0.5, 0}, {0, 0, 2});
    CHECK(scaled_jacobian(box) == doctest::Approx(1.0));
    CHECK(hex_edge_ratio(box) == doctest::Approx(6.0));
    CHECK(hex_volume(box) == doctest::Approx(3.0));

    // sheared parallelepiped: every corner sees the same normalised determinant det / (|a||b||c|)
    const Vec3 a(1, 0, 0), b(1, 1, 0), c(0.2, 0.3, 1.5);
    const auto pp = parallelepiped(a, b, c);
    const double expect = a.dot(b.cross(c)) / (a.norm() * b.norm() * c.norm());
    CHECK(scaled_jacobian(pp) == doctest::Approx(expect).epsilon(1e-14));
    CHECK(scaled_jacobian(parallelepiped({1, 0, 0}, {1, 1, 0}, {0, 0, 1})) == doctest::Approx(1.0 / std::sqrt(2.0)));
    CHECK(hex_volume(pp) == doctest::Approx(a.dot(b.cross(c))));

    // inverted (mirrored) hex: negative
    auto mirrored = cube;
    for (Point& p : mirrored) p.z() = -p.z();
    CHECK(scaled_jacobian(mirrored) < 0);
    CHECK(scaled_jacobian(mirrored) == doctest::Approx(-1.0));
    CHECK(hex_volume(mirrored) == doctest::Approx(-1.0));
    // one corner pushed through the opposite face: negative at that corner
    auto dented = cube;
    dented[6] = Point(0.3, 0.3, 0.3);
    CHECK(scaled_jacobian(dented) < 0);

    // degenerate: collapsed edge -> flagged, value 0 (never 1e30), edge ratio infinite
    auto collapsed = cube;
    collapsed[1] = collapsed[0];
    const HexJacobian j = hex_jacobian(collapsed);
    CHECK(j.degenerate);
    CHECK(j.scaled_jacobian == 0.0);
    CHECK(std::isinf(hex_edge_ratio(collapsed)));
    CHECK(hex_edge_lengths(collapsed).min == 0.0);
}

TEST_CASE("hex volume: warped faces are handled by the 24-tet split (translation invariant, additive)") {
    auto c = unit_cube();
    c[6] += Vec3(0.2, -0.1, 0.3);  // top and two side faces become non-planar
    const double v = hex_volume(c);
    auto shifted = c;
    for (Point& p : shifted) p += Vec3(1e3, -2e3, 5e2);
    CHECK(hex_volume(shifted) == doctest::Approx(v).epsilon(1e-9));
    // trilinear volume of this hex: integrate det J with a 2x2x2 Gauss rule (exact for this polynomial degree
    // only for planar faces, so compare loosely) -> the split is close to the trilinear volume
    double tri = 0;
    const double g = 0.5 / std::sqrt(3.0);
    for (double x : {0.5 - g, 0.5 + g})
        for (double y : {0.5 - g, 0.5 + g})
            for (double z : {0.5 - g, 0.5 + g}) {
                Eigen::Matrix3d J = Eigen::Matrix3d::Zero();
                for (int i = 0; i < 8; ++i) {
                    const auto& k = hex_topology::corner_coords[i];
                    const double wx = k[0] ? x : 1 - x, wy = k[1] ? y : 1 - y, wz = k[2] ? z : 1 - z;
                    const double dx = k[0] ? 1 : -1, dy = k[1] ? 1 : -1, dz = k[2] ? 1 : -1;
                    J.col(0) += c[i] * dx * wy * wz;
                    J.col(1) += c[i] * wx * dy * wz;
                    J.col(2) += c[i] * wx * wy * dz;
                }
                tri += J.determinant() / 8.0;
            }
    CHECK(v == doctest::Approx(tri).epsilon(0.02));
}

TEST_CASE("summarize_quality: counts, percentiles, histogram and worst hex") {
    std::vector<std::array<Point, 8>> hexes;
    // 10 cubes (1.0), 5 parallelepipeds at 1/sqrt2, 1 mirrored (-1), 1 degenerate
    for (int i = 0; i < 10; ++i) hexes.push_back(unit_cube());
    for (int i = 0; i < 5; ++i) hexes.push_back(parallelepiped({1, 0, 0}, {1, 1, 0}, {0, 0, 1}));
    auto mirrored = unit_cube();
    for (Point& p : mirrored) p.z() = -p.z();
    hexes.push_back(mirrored);
    auto collapsed = unit_cube();
    collapsed[1] = collapsed[0];
    hexes.push_back(collapsed);
    const HexMesh m = mesh_of(hexes);
    const QualitySummary s = summarize_quality(m, 1);
    CHECK(s.count == 17);
    CHECK(s.degenerate == 1);
    CHECK(s.evaluated == 16);
    CHECK(s.min == doctest::Approx(-1.0));
    CHECK(s.max == doctest::Approx(1.0));
    CHECK(s.mean == doctest::Approx((10.0 + 5.0 / std::sqrt(2.0) - 1.0) / 16.0));
    CHECK(s.below_0 == 1);
    CHECK(s.below_0_2 == 1);
    CHECK(s.below_0_5 == 1);
    CHECK(s.p50 == doctest::Approx(1.0));
    // sorted: -1, 0.707 x5, 1 x10; p5 at rank 0.75 -> between -1 and 0.707
    CHECK(s.p5 == doctest::Approx(-1.0 + 0.75 * (1.0 / std::sqrt(2.0) + 1.0)));
    CHECK(s.p1 == doctest::Approx(-1.0 + 0.15 * (1.0 / std::sqrt(2.0) + 1.0)));
    CHECK(s.worst_hex == 16);  // the degenerate one comes first
    std::size_t total = 0;
    for (std::size_t c : s.histogram) total += c;
    CHECK(total == 16);
    CHECK(s.histogram[19] == 10);  // [0.9, 1.0]
    CHECK(s.histogram[17] == 5);   // [0.7, 0.8)
    CHECK(s.histogram[0] == 1);    // [-1.0, -0.9)
    CHECK(s.edge_ratio_min == doctest::Approx(1.0));
    CHECK(s.edge_ratio_max == doctest::Approx(std::sqrt(2.0)));
    CHECK(s.worst_edge_ratio_hex == 10);
    // without the degenerate hex the worst is the mirrored one
    HexMesh m2 = m;
    m2.hexes.pop_back();
    CHECK(summarize_quality(m2).worst_hex == 15);
    // per-hex values
    const auto sj = scaled_jacobians(m, 2);
    REQUIRE(sj.size() == 17);
    CHECK(sj[15] == doctest::Approx(-1.0));
    CHECK(sj[16] == 0.0);

    const std::string json = to_json(s);
    CHECK(json.find("\"count\":17") != std::string::npos);
    CHECK(json.find("\"degenerate\":1") != std::string::npos);
    CHECK(json.find("\"counts\":[1,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,5,0,10]") != std::string::npos);
    CHECK(json.find("1e30") == std::string::npos);
    const std::string text = to_text(s);
    CHECK(text.find("histogram") != std::string::npos);
    CHECK(text.find("[ 0.9, 1.0]         10 " + std::string(50, '#')) != std::string::npos);
    CHECK(text.find("[-1.0,-0.9)          1 #####\n") != std::string::npos);
}

TEST_CASE("summarize_quality: empty mesh and all-degenerate mesh give NaN statistics, null in JSON") {
    const QualitySummary e = summarize_quality(HexMesh{});
    CHECK(e.count == 0);
    CHECK(std::isnan(e.min));
    CHECK(e.worst_hex == invalid_index);
    auto collapsed = unit_cube();
    for (Point& p : collapsed) p = Point::Zero();
    const QualitySummary d = summarize_quality(mesh_of({collapsed}));
    CHECK(d.degenerate == 1);
    CHECK(d.evaluated == 0);
    CHECK(d.worst_hex == 0);
    CHECK(to_json(d).find("\"min\":null") != std::string::npos);
}

TEST_CASE("summarize_quality is the same on any thread count") {
    const HexMesh m = mesh_of(random_hexes(20000, 0.35, 11));
    const std::string ref = to_json(summarize_quality(m, 1));
    CHECK(to_json(summarize_quality(m, 2)) == ref);
    CHECK(to_json(summarize_quality(m, 3)) == ref);
    CHECK(to_json(summarize_quality(m, 7)) == ref);
    const QualitySummary s = summarize_quality(m, 2);
    CHECK(s.below_0 > 0);  // the perturbation is strong enough to invert some
    CHECK(s.below_0 < s.below_0_2);
    CHECK(s.p1 <= s.p5);
    CHECK(s.p5 <= s.p50);
    CHECK(s.p50 <= s.max);
    CHECK(s.min <= s.p1);
}

TEST_CASE("scaled Jacobian and edge ratio agree with VTK's vtkMeshQuality to 1e-9") {
    if (!hexgen_test::have_python()) {
        MESSAGE("skipped: no python3");
        return;
    }
    const std::string py = HEXGEN_PYTHON3;
    if (hexgen_test::run("\"" + py + "\" -c \"import vtk\" > /dev/null 2>&1") != 0) {
        MESSAGE("skipped: python3 has no vtk module");
        return;
    }
    // 300 perturbed hexes, a few of them inverted, plus exact cases
    auto hexes = random_hexes(150, 0.3, 5);
    for (const auto& h : random_hexes(150, 0.3, 6, false)) hexes.push_back(h);
    hexes.push_back(unit_cube());
    hexes.push_back(parallelepiped({1, 0, 0}, {1, 1, 0}, {0.2, 0.3, 1.5}));
    const HexMesh m = mesh_of(hexes);

    const auto vtk_file = hexgen_test::tmp_file("quality_vs_vtk.vtk");
    const auto script = hexgen_test::tmp_file("quality_vs_vtk.py");
    const auto out = hexgen_test::tmp_file("quality_vs_vtk.txt");
    {
        std::ofstream f(vtk_file);
        f.precision(17);
        f << "# vtk DataFile Version 3.0\nhexgen quality test\nASCII\nDATASET UNSTRUCTURED_GRID\n";
        f << "POINTS " << m.points.size() << " double\n";
        for (const Point& p : m.points) f << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
        f << "CELLS " << m.hexes.size() << ' ' << m.hexes.size() * 9 << '\n';
        for (const Hex& h : m.hexes) {
            f << 8;
            for (Index i : h) f << ' ' << i;
            f << '\n';
        }
        f << "CELL_TYPES " << m.hexes.size() << '\n';
        for (std::size_t i = 0; i < m.hexes.size(); ++i) f << "12\n";
    }
    {
        std::ofstream s(script);
        s << "import sys, vtk\n"
             "r = vtk.vtkUnstructuredGridReader(); r.SetFileName(sys.argv[1]); r.Update()\n"
             "out = open(sys.argv[2], 'w')\n"
             "for measure in ('sj', 'er'):\n"
             "    q = vtk.vtkMeshQuality(); q.SetInputData(r.GetOutput())\n"
             "    if measure == 'sj': q.SetHexQualityMeasureToScaledJacobian()\n"
             "    else: q.SetHexQualityMeasureToEdgeRatio()\n"
             "    q.Update()\n"
             "    a = q.GetOutput().GetCellData().GetArray('Quality')\n"
             "    out.write(' '.join(repr(a.GetValue(i)) for i in range(a.GetNumberOfTuples())) + '\\n')\n";
    }
    REQUIRE(hexgen_test::run("\"" + py + "\" \"" + script.string() + "\" \"" + vtk_file.string() + "\" \"" +
                             out.string() + "\"") == 0);
    std::ifstream in(out);
    std::string line_sj, line_er;
    std::getline(in, line_sj);
    std::getline(in, line_er);
    std::istringstream ssj(line_sj), ser(line_er);
    std::vector<double> vsj, ver;
    for (double x; ssj >> x;) vsj.push_back(x);
    for (double x; ser >> x;) ver.push_back(x);
    REQUIRE(vsj.size() == m.hexes.size());
    REQUIRE(ver.size() == m.hexes.size());
    const auto ours = scaled_jacobians(m, 2);
    const auto ours_er = edge_ratios(m, 2);
    // VTK 9.1's Verdict takes the longest edge among the first six edges only (its hex_edge_ratio compares
    // the maxima of edge pairs ab, cd, ef and forgets gh, ij, kl); the shortest edge is over all 12. We keep
    // the documented definition (longest of all 12 / shortest): where the longest edge is among the first
    // six both agree, elsewhere VTK 9.1 must equal that variant (so the comparison still checks every hex).
    auto vtk91_variant = [&](std::size_t h) {
        const auto c = m.corners(static_cast<Index>(h));
        double lo = 1e300, hi = 0;
        for (int e = 0; e < 12; ++e) {
            const double l = (c[hex_topology::edges[e][1]] - c[hex_topology::edges[e][0]]).norm();
            lo = std::min(lo, l);
            if (e < 6) hi = std::max(hi, l);
        }
        return hi / lo;
    };
    int negative = 0, er_same = 0, er_variant = 0, er_bad = 0;
    double worst = 0;
    for (std::size_t h = 0; h < m.hexes.size(); ++h) {
        worst = std::max(worst, std::abs(ours[h] - vsj[h]));
        negative += ours[h] < 0;
        if (std::abs(ours_er[h] - ver[h]) <= 1e-9 * ver[h]) ++er_same;
        else if (std::abs(vtk91_variant(h) - ver[h]) <= 1e-9 * ver[h] && ours_er[h] > ver[h]) ++er_variant;
        else ++er_bad;
    }
    MESSAGE("max |ours - vtk| scaled Jacobian " << worst << "; edge ratio: " << er_same << " equal, " << er_variant
                                                  << " differ by VTK 9.1's first-six-edges maximum, " << er_bad
                                                  << " wrong; inverted " << negative << " of " << m.hexes.size());
    CHECK(worst <= 1e-9);
    CHECK(er_bad == 0);
    CHECK(er_same >= 50);  // plenty of hexes have their longest edge among the first six
    CHECK(negative > 0);                   // the sample covers inverted hexes
    CHECK(vsj[300] == doctest::Approx(1.0));  // and the exact ones
}
