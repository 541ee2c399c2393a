// write_mesh: every format round-trips through read_mesh, loads in real clients (gmsh, meshio, VTK), and
// a failed write leaves nothing behind (or the old file untouched).
#include <doctest/doctest.h>
#include <hexgen/io/read_mesh.hpp>
#include <hexgen/io/write_mesh.hpp>

#include <fstream>
#include <random>
#include <set>
#include <sstream>

#include "test_support.hpp"

using namespace hexgen;
using hexgen_test::slurp;
using hexgen_test::tmp_file;

namespace {

/// n^3 grid of unit hexes; region = 1 + (i >= n/2) + 2 (j >= n/2) (or values with 0 / negatives when
/// odd_values), level = k, boundary from compute_boundary tagged by face; optional random perturbation.
HexMesh make_grid(int n, bool perturb = false, bool odd_values = false) {
    HexMesh m;
    std::mt19937 rng(12345);
    std::uniform_real_distribution<double> u(-0.2, 0.2);
    for (int k = 0; k <= n; ++k)
        for (int j = 0; j <= n; ++j)
            for (int i = 0; i <= n; ++i) {
                Point p(i, j, k);
                if (perturb) p += Point(u(rng), u(rng), u(rng)) * 1.0000001;  // non-representable decimals
                m.points.push_back(p * 0.1);
            }
    auto id = [&](int i, int j, int k) { return (k * (n + 1) + j) * (n + 1) + i; };
    std::vector<std::int32_t> region, level;
    for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                m.hexes.push_back({id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k), id(i, j, k + 1),
                                   id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)});
                const int r = 1 + (2 * i >= n) + 2 * (2 * j >= n);
                region.push_back(odd_values ? r - 2 : r);  // -1, 0, 1, 2
                level.push_back(k);
            }
    m.cell_attributes["region"] = region;
    m.cell_attributes["level"] = level;
    compute_boundary(m);
    for (auto& b : m.boundary) b.tag = odd_values ? b.face - 2 : 10 + b.face;
    return m;
}

struct Case {
    std::string file;
    WriteOptions options;
    bool all_attributes;   // every attribute survives (else only "region")
    bool boundary;         // boundary quads survive
    std::set<std::string> dropped = {};  // attributes the format cannot carry
};

std::vector<Case> all_cases(const std::string& stem) {
    WriteOptions bin, asc, m22, m22a;
    asc.ascii = true;
    m22.msh_version = 22;
    m22a.msh_version = 22;
    m22a.ascii = true;
    return {
        {stem + "_bin.vtu", bin, true, false},   {stem + "_ascii.vtu", asc, true, false}, {stem + "_bin.vtk", bin, true, false},
        {stem + "_ascii.vtk", asc, true, false}, {stem + "_41.msh", bin, true, true},     {stem + "_41a.msh", asc, true, true},
        {stem + "_22.msh", m22, false, true},    {stem + "_22a.msh", m22a, false, true},  {stem + ".mesh", bin, false, true},
        {stem + ".inp", bin, true, true},
    };
}

std::multiset<std::pair<std::array<Index, 4>, std::int32_t>> quad_set(const HexMesh& m) {
    std::multiset<std::pair<std::array<Index, 4>, std::int32_t>> s;
    for (const auto& b : m.boundary) {
        auto k = b.nodes;
        std::sort(k.begin(), k.end());
        s.insert({k, b.tag});
    }
    return s;
}

void check_round_trip(const HexMesh& m, const Case& c) {
    CAPTURE(c.file);
    const auto path = tmp_file(c.file);
    write_mesh(m, path, c.options);
    ReadMeshInfo info;
    const HexMesh r = read_mesh(path, info);
    CHECK(info.skipped_cells == 0);
    REQUIRE(r.num_points() == m.num_points());
    REQUIRE(r.num_hexes() == m.num_hexes());
    double err = 0;
    for (Index i = 0; i < m.num_points(); ++i) err = std::max(err, (r.points[i] - m.points[i]).cwiseAbs().maxCoeff());
    CHECK(err <= 1e-12);
    CHECK(r.points == m.points);  // shortest round-trip text and raw binary are both exact
    CHECK(r.hexes == m.hexes);
    for (const auto& attribute : m.cell_attributes) {
        const std::string& name = attribute.first;
        const std::vector<std::int32_t>& values = attribute.second;
        if (!c.all_attributes && name != "region") continue;
        CAPTURE(name);
        REQUIRE(r.cell_attributes.count(name) == 1);
        CHECK(r.cell_attributes.at(name) == values);
    }
    if (!c.all_attributes) CHECK(r.cell_attributes.count("level") == 0);
    CHECK(r.cell_attributes.count("scaled_jacobian") == 0);  // float arrays are dropped
    if (c.boundary) {
        REQUIRE(r.boundary.size() == m.boundary.size());
        CHECK(quad_set(r) == quad_set(m));
        // hex and face are recovered; the quad is that face, outward
        for (const auto& b : r.boundary) {
            REQUIRE(b.hex >= 0);
            REQUIRE(b.face >= 0);
            const Quad f = r.face(b.hex, b.face);
            auto x = f, y = b.nodes;
            std::sort(x.begin(), x.end());
            std::sort(y.begin(), y.end());
            CHECK(x == y);
        }
    } else {
        CHECK(r.boundary.empty());
    }
}

bool no_temp_files_in(const std::filesystem::path& dir) {
    for (const auto& e : std::filesystem::directory_iterator(dir))
        if (e.path().filename().string().find(".hexgen-tmp-") != std::string::npos) return false;
    return true;
}

}  // namespace

TEST_CASE("write_mesh: every format round-trips through read_mesh (3x3x3 grid)") {
    const HexMesh m = make_grid(3);
    REQUIRE(m.boundary.size() == 54);
    for (const Case& c : all_cases("rt_grid")) check_round_trip(m, c);
}

TEST_CASE("write_mesh: perturbed grid with zero / negative regions and tags round-trips") {
    const HexMesh m = make_grid(4, true, true);
    for (const Case& c : all_cases("rt_perturbed")) check_round_trip(m, c);
}

TEST_CASE("write_mesh: mesh without attributes or boundary") {
    HexMesh m = make_grid(2);
    m.cell_attributes.clear();
    m.boundary.clear();
    for (const Case& c : all_cases("rt_plain")) {
        CAPTURE(c.file);
        const auto path = tmp_file(c.file);
        write_mesh(m, path, c.options);
        const HexMesh r = read_mesh(path);
        CHECK(r.points == m.points);
        CHECK(r.hexes == m.hexes);
        CHECK(r.cell_attributes.empty());
        CHECK(r.boundary.empty());
    }
}

TEST_CASE("write_mesh: boundary quads without hex/face are resolved for Abaqus") {
    HexMesh m = make_grid(2);
    for (auto& b : m.boundary) b.hex = invalid_index, b.face = -1;
    const auto path = tmp_file("resolve.inp");
    write_mesh(m, path);
    const HexMesh r = read_mesh(path);
    CHECK(quad_set(r) == quad_set(make_grid(2)));
    // a quad that is no hex face cannot be an Abaqus element face
    m.boundary[0].nodes = {0, 1, 2, 3};
    CHECK_THROWS_AS(write_mesh(m, tmp_file("resolve_bad.inp")), Error);
}

TEST_CASE("write_mesh: VTU binary layout is appended raw with UInt64 headers; legacy VTK is big-endian") {
    const HexMesh m = make_grid(2);
    write_mesh(m, tmp_file("layout.vtu"));
    const std::string vtu = slurp(tmp_file("layout.vtu"));
    CHECK(vtu.find("header_type=\"UInt64\"") != std::string::npos);
    CHECK(vtu.find("<AppendedData encoding=\"raw\">") != std::string::npos);
    CHECK(vtu.find("Name=\"scaled_jacobian\"") != std::string::npos);
    WriteOptions no_sj;
    no_sj.scaled_jacobian = false;
    write_mesh(m, tmp_file("layout_nosj.vtu"), no_sj);
    CHECK(slurp(tmp_file("layout_nosj.vtu")).find("scaled_jacobian") == std::string::npos);

    write_mesh(m, tmp_file("layout.vtk"));
    const std::string vtk = slurp(tmp_file("layout.vtk"));
    REQUIRE(vtk.rfind("# vtk DataFile Version 3.0\n", 0) == 0);
    const auto pos = vtk.find("POINTS 27 double\n");
    REQUIRE(pos != std::string::npos);
    // second point is (0.1, 0, 0): its x is the 4th double; big-endian 0.1 = 3F B9 99 99 99 99 99 9A
    const unsigned char* x = reinterpret_cast<const unsigned char*>(vtk.data() + pos + 17 + 24);
    CHECK(x[0] == 0x3F);
    CHECK(x[1] == 0xB9);
    CHECK(x[7] == 0x9A);

    write_mesh(m, tmp_file("layout.msh"));
    const std::string msh = slurp(tmp_file("layout.msh"));
    CHECK(msh.rfind("$MeshFormat\n4.1 1 8\n", 0) == 0);
    for (const char* s : {"$PhysicalNames", "$Entities", "$Nodes", "$Elements", "\"region_1\"", "\"boundary_10\""})
        CHECK(msh.find(s) != std::string::npos);
    write_mesh(m, tmp_file("layout.inp"));
    const std::string inp = slurp(tmp_file("layout.inp"));
    for (const char* s : {"*NODE", "*ELEMENT, TYPE=C3D8", "*ELSET, ELSET=region_1", "*NSET, NSET=region_1", "*SURFACE, NAME=boundary_10", ", S1\n"})
        CHECK(inp.find(s) != std::string::npos);
    write_mesh(m, tmp_file("layout.mesh"));
    const std::string medit = slurp(tmp_file("layout.mesh"));
    for (const char* s : {"MeshVersionFormatted 2", "Dimension 3", "Vertices\n27", "Quadrilaterals\n24", "Hexahedra\n8", "End"})
        CHECK(medit.find(s) != std::string::npos);
}

TEST_CASE("write_mesh: failures leave nothing behind and never truncate an existing file") {
    const HexMesh m = make_grid(2);
    const auto dir = tmp_file("");
    // missing folder
    const auto missing = tmp_file("no_such_folder/x.vtu");
    CHECK_THROWS_AS(write_mesh(m, missing), Error);
    CHECK_FALSE(std::filesystem::exists(missing));
    // unknown extension
    CHECK_THROWS_WITH_AS(write_mesh(m, tmp_file("x.stl")), doctest::Contains("unknown mesh file extension"), Error);
    CHECK_FALSE(std::filesystem::exists(tmp_file("x.stl")));
    // bad msh version
    WriteOptions bad;
    bad.msh_version = 30;
    CHECK_THROWS_AS(write_mesh(m, tmp_file("badversion.msh"), bad), Error);
    CHECK_FALSE(std::filesystem::exists(tmp_file("badversion.msh")));
    // invalid hex index: every format keeps the old content
    HexMesh broken = m;
    broken.hexes[3][5] = broken.num_points() + 7;
    for (const char* name : {"keep.vtu", "keep.vtk", "keep.msh", "keep.mesh", "keep.inp"}) {
        CAPTURE(name);
        const auto path = tmp_file(name);
        {
            std::ofstream f(path, std::ios::binary);
            f << "old content";
        }
        try {
            write_mesh(broken, path);
            FAIL("no error");
        } catch (const Error& e) {
            CHECK(e.where().element == 3);
            CHECK(std::string(e.what()).find(name) != std::string::npos);
        }
        CHECK(slurp(path) == "old content");
    }
    // attribute of the wrong length
    HexMesh short_attr = m;
    short_attr.cell_attributes["level"].pop_back();
    CHECK_THROWS_AS(write_mesh(short_attr, tmp_file("keep.vtu")), Error);
    CHECK(slurp(tmp_file("keep.vtu")) == "old content");
    // a successful write replaces it
    write_mesh(m, tmp_file("keep.vtu"));
    CHECK(read_mesh(tmp_file("keep.vtu")).num_hexes() == 8);
    CHECK(no_temp_files_in(dir));
}

TEST_CASE("write_mesh: thread count does not change the output") {
    const HexMesh m = make_grid(6, true);
    WriteOptions one, two;
    one.threads = 1;
    two.threads = 2;
    write_mesh(m, tmp_file("t1.vtu"), one);
    write_mesh(m, tmp_file("t2.vtu"), two);
    CHECK(slurp(tmp_file("t1.vtu")) == slurp(tmp_file("t2.vtu")));
}

// ---------------------------------------------------------------- real clients

TEST_CASE("gmsh loads every .msh with the right element counts") {
    if (!hexgen_test::have_gmsh()) {
        MESSAGE("skipped: gmsh not found");
        return;
    }
    const HexMesh m = make_grid(3);
    for (const Case& c : all_cases("gmsh_grid")) {
        if (c.file.find(".msh") == std::string::npos) continue;
        CAPTURE(c.file);
        const auto path = tmp_file(c.file);
        write_mesh(m, path, c.options);
        const auto geo = tmp_file(c.file + ".geo"), out = tmp_file(c.file + ".out");
        {
            std::ofstream g(geo);
            g << "Merge \"" << path.string() << "\";\n"
              << "Printf(\"hexgen-count %g %g %g\", Mesh.NbHexahedra, Mesh.NbQuadrangles, Mesh.NbNodes);\n";
        }
        const int rc = hexgen_test::run(std::string(HEXGEN_GMSH) + " - \"" + geo.string() + "\" > \"" + out.string() + "\" 2>&1");
        const std::string log = slurp(out);
        CAPTURE(log);
        CHECK(rc == 0);
        CHECK(log.find("Error") == std::string::npos);
        CHECK(log.find("hexgen-count 27 54 64") != std::string::npos);
    }
}

TEST_CASE("meshio reads every file written, with the right hexahedra and points") {
    if (!hexgen_test::have_python()) {
        MESSAGE("skipped: python3 not found");
        return;
    }
    const HexMesh m = make_grid(3, true);
    std::vector<std::string> files;
    for (const Case& c : all_cases("meshio_grid")) {
        write_mesh(m, tmp_file(c.file), c.options);
        files.push_back(tmp_file(c.file).string());
    }
    const auto script = tmp_file("meshio_check.py"), out = tmp_file("meshio_check.out");
    {
        std::ofstream py(script);
        py << "import sys, meshio\n"
              "for f in sys.argv[1:]:\n"
              "    fmt = 'gmsh' if f.endswith('.msh') else None\n"
              "    try:\n"
              "        m = meshio.read(f, file_format=fmt)\n"
              "        h = sum(len(c.data) for c in m.cells if c.type == 'hexahedron')\n"
              "        q = sum(len(c.data) for c in m.cells if c.type == 'quad')\n"
              "        print('OK', f, len(m.points), h, q)\n"
              "    except Exception as e:\n"
              "        print('FAIL', f, repr(e))\n";
    }
    std::string cmd = std::string(HEXGEN_PYTHON3) + " \"" + script.string() + "\"";
    for (const auto& f : files) cmd += " \"" + f + "\"";
    REQUIRE(hexgen_test::run(cmd + " > \"" + out.string() + "\" 2>&1") == 0);
    const std::string log = slurp(out);
    CAPTURE(log);
    for (const Case& c : all_cases("meshio_grid")) {
        const std::string quads = c.boundary && c.file.find(".inp") == std::string::npos ? "54" : "0";
        const std::string want = "OK " + tmp_file(c.file).string() + " 64 27 " + quads + "\n";
        CAPTURE(want);
        CHECK(log.find(want) != std::string::npos);
    }
}

TEST_CASE("VTK reads the .vtu and legacy .vtk files (points, hexes, cell data)") {
    if (!hexgen_test::have_python()) {
        MESSAGE("skipped: python3 not found");
        return;
    }
    const HexMesh m = make_grid(3, true);
    std::vector<std::string> files;
    for (const Case& c : all_cases("vtk_grid"))
        if (c.file.find(".vt") != std::string::npos) {
            write_mesh(m, tmp_file(c.file), c.options);
            files.push_back(tmp_file(c.file).string());
        }
    std::int64_t region_sum = 0;
    for (auto v : m.cell_attributes.at("region")) region_sum += v;
    double sj_min = 1;
    for (Index h = 0; h < m.num_hexes(); ++h) sj_min = std::min(sj_min, scaled_jacobian(m.corners(h)));
    const auto script = tmp_file("vtk_check.py"), out = tmp_file("vtk_check.out");
    {
        std::ofstream py(script);
        py << "import sys, vtk\n"
              "for f in sys.argv[1:]:\n"
              "    if f.endswith('.vtu'):\n"
              "        r = vtk.vtkXMLUnstructuredGridReader()\n"
              "    else:\n"
              "        r = vtk.vtkUnstructuredGridReader(); r.ReadAllScalarsOn()\n"
              "    r.SetFileName(f); r.Update(); g = r.GetOutput(); cd = g.GetCellData()\n"
              "    hexes = sum(1 for i in range(g.GetNumberOfCells()) if g.GetCellType(i) == 12)\n"
              "    reg = cd.GetArray('region'); sj = cd.GetArray('scaled_jacobian')\n"
              "    rs = int(sum(reg.GetValue(i) for i in range(reg.GetNumberOfTuples()))) if reg else -1\n"
              "    smin = sj.GetRange()[0] if sj else -9\n"
              "    print('VTK', f, g.GetNumberOfPoints(), hexes, rs, '%.12f' % smin)\n";
    }
    std::string cmd = std::string(HEXGEN_PYTHON3) + " \"" + script.string() + "\"";
    for (const auto& f : files) cmd += " \"" + f + "\"";
    REQUIRE(hexgen_test::run(cmd + " > \"" + out.string() + "\" 2>&1") == 0);
    const std::string log = slurp(out);
    CAPTURE(log);
    char sj_text[32];
    std::snprintf(sj_text, sizeof sj_text, "%.12f", sj_min);
    for (const auto& f : files) {
        const std::string want = "VTK " + f + " 64 27 " + std::to_string(region_sum) + " " + sj_text + "\n";
        CAPTURE(want);
        CHECK(log.find(want) != std::string::npos);
    }
}
