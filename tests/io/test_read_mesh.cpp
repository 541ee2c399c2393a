// read_mesh: files written by other tools (VTK, meshio), hand-written variants (mixed cells, voxels,
// version 5 legacy VTK, non-contiguous MSH tags, Abaqus sets), located errors on bad files, and
// robustness against truncated / corrupted input (always hexgen::Error, never a crash).
#include <doctest/doctest.h>
#include <hexgen/io/read_mesh.hpp>
#include <hexgen/io/write_mesh.hpp>

#include <fstream>
#include <sstream>

#include "test_support.hpp"

using namespace hexgen;
using hexgen_test::slurp;
using hexgen_test::tmp_file;

namespace {

HexMesh small_grid(int n, bool perturb = false) {
    HexMesh m;
    std::mt19937 rng(99);
    std::uniform_real_distribution<double> u(-0.05, 0.05);
    for (int k = 0; k <= n; ++k)
        for (int j = 0; j <= n; ++j)
            for (int i = 0; i <= n; ++i) {
                m.points.emplace_back(i * 0.5, j * 0.25 + 0.01 * i, k * 0.125);
                if (perturb) m.points.back() += Point(u(rng), u(rng), u(rng));
            }
    auto id = [&](int i, int j, int k) { return (k * (n + 1) + j) * (n + 1) + i; };
    std::vector<std::int32_t> region, level;
    for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                m.hexes.push_back({id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k), id(i, j, k + 1),
                                   id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)});
                region.push_back(1 + (2 * i >= n));
                level.push_back(j);
            }
    m.cell_attributes["region"] = region;
    m.cell_attributes["level"] = level;
    compute_boundary(m);
    return m;
}

void save(const std::filesystem::path& p, const std::string& text) {
    std::ofstream f(p, std::ios::binary);
    f << text;
}

/// Runs read_mesh and returns the Error (fails the test when there is none).
Error read_error(const std::filesystem::path& p) {
    try {
        read_mesh(p);
    } catch (const Error& e) {
        return e;
    }
    FAIL("read_mesh did not throw");
    return Error("");
}

}  // namespace

TEST_CASE("read_mesh: legacy VTK with mixed cells keeps the hexes and counts the rest") {
    const auto p = tmp_file("mixed.vtk");
    save(p,
         "# vtk DataFile Version 2.0\nmixed\nASCII\nDATASET UNSTRUCTURED_GRID\n"
         "POINTS 9 float\n0 0 0 1 0 0 1 1 0 0 1 0 0 0 1 1 0 1 1 1 1 0 1 1 2 0 0\n"
         "CELLS 3 18\n4 0 1 3 4\n8 0 1 2 3 4 5 6 7\n3 1 8 2\n"
         "CELL_TYPES 3\n10\n12\n5\n"
         "CELL_DATA 3\nSCALARS mat int\nLOOKUP_TABLE default\n7 8 9\n"
         "FIELD FieldData 2\nid 1 3 int\n100 200 300\nw 1 3 double\n0.5 0.5 0.5\n"
         "POINT_DATA 9\nSCALARS t float 1\nLOOKUP_TABLE default\n0 0 0 0 0 0 0 0 0\n");
    ReadMeshInfo info;
    const HexMesh m = read_mesh(p, info);
    CHECK(info.format == "vtk");
    CHECK(m.num_points() == 9);
    REQUIRE(m.num_hexes() == 1);
    CHECK(m.hexes[0] == Hex{0, 1, 2, 3, 4, 5, 6, 7});
    CHECK(info.skipped_cells == 2);
    CHECK(info.skipped_by_type.at("tetra") == 1);
    CHECK(info.skipped_by_type.at("triangle") == 1);
    CHECK(m.cell_attributes.at("mat") == std::vector<std::int32_t>{8});
    CHECK(m.cell_attributes.at("id") == std::vector<std::int32_t>{200});
    CHECK(m.cell_attributes.count("w") == 0);
}

TEST_CASE("read_mesh: legacy VTK 5.1 OFFSETS/CONNECTIVITY and METADATA") {
    const auto p = tmp_file("v51.vtk");
    save(p,
         "# vtk DataFile Version 5.1\nv51\nASCII\nDATASET UNSTRUCTURED_GRID\n"
         "POINTS 8 double\n0 0 0 1 0 0 1 1 0 0 1 0 0 0 1 1 0 1 1 1 1 0 1 1\n"
         "METADATA\nINFORMATION 0\n\n"
         "CELLS 2 8\nOFFSETS vtktypeint64\n0 8\nCONNECTIVITY vtktypeint64\n0 1 2 3 4 5 6 7\n"
         "CELL_TYPES 1\n12\n");
    const HexMesh m = read_mesh(p);
    REQUIRE(m.num_hexes() == 1);
    CHECK(m.hexes[0][6] == 6);
}

TEST_CASE("read_mesh: VTU inline ascii written by hand, with a voxel and a quad") {
    const auto p = tmp_file("hand.vtu");
    save(p,
         "<?xml version=\"1.0\"?>\n<!-- a comment -->\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\">\n<UnstructuredGrid><Piece NumberOfPoints=\"8\" NumberOfCells=\"2\">\n"
         "<Points><DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"ascii\">0 0 0 1 0 0 0 1 0 1 1 0 0 0 1 1 0 1 0 1 1 1 1 1</DataArray></Points>\n"
         "<Cells><DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">0 1 2 3 4 5 6 7 0 1 3 2</DataArray>\n"
         "<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">8 12</DataArray>\n"
         "<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">11 9</DataArray></Cells>\n"
         "<CellData><DataArray type=\"Int64\" Name=\"mat\" format=\"ascii\">5 6</DataArray></CellData>\n"
         "</Piece></UnstructuredGrid></VTKFile>\n");
    ReadMeshInfo info;
    const HexMesh m = read_mesh(p, info);
    REQUIRE(m.num_hexes() == 1);
    CHECK(m.hexes[0] == Hex{0, 1, 3, 2, 4, 5, 7, 6});  // voxel order -> hex order
    CHECK(info.skipped_by_type.at("quad") == 1);
    CHECK(m.cell_attributes.at("mat") == std::vector<std::int32_t>{5});
}

TEST_CASE("read_mesh: MSH 4.1 with non-contiguous node tags and unnamed physical groups") {
    const auto p = tmp_file("tags.msh");
    save(p,
         "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n"
         "$Entities\n0 0 1 1\n7 0 0 0 1 1 1 1 42 0\n3 0 0 0 1 1 1 1 5 0\n$EndEntities\n"
         "$Nodes\n2 8 10 80\n3 3 0 5\n10\n20\n30\n40\n50\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n"
         "3 3 0 3\n60\n70\n80\n1 0 1\n1 1 1\n0 1 1\n$EndNodes\n"
         "$Elements\n3 3 1 9\n3 3 5 1\n9 10 20 30 40 50 60 70 80\n2 7 3 1\n4 10 40 30 20\n0 3 15 1\n1 10\n$EndElements\n"
         "$Comments\nanything\n$EndComments\n");
    ReadMeshInfo info;
    const HexMesh m = read_mesh(p, info);
    REQUIRE(m.num_hexes() == 1);
    CHECK(m.hexes[0] == Hex{0, 1, 2, 3, 4, 5, 6, 7});
    CHECK(m.cell_attributes.at("region") == std::vector<std::int32_t>{5});
    REQUIRE(m.boundary.size() == 1);
    CHECK(m.boundary[0].tag == 42);
    CHECK(m.boundary[0].hex == 0);
    CHECK(m.boundary[0].face == 0);
    CHECK(info.skipped_by_type.at("vertex") == 1);
}

TEST_CASE("read_mesh: Abaqus with GENERATE sets, continuation lines, surfaces by set and C3D8R") {
    const auto p = tmp_file("hand.inp");
    save(p,
         "** comment\n*Heading\n x\n*Node\n 11, 0., 0., 0.\n 12, 1., 0., 0.\n 13, 1., 1., 0.\n 14, 0., 1., 0.\n"
         " 15, 0., 0., 1.\n 16, 1., 0., 1.\n 17, 1., 1., 1.\n 18, 0., 1., 1.\n 19, 2., 0., 0.\n"
         "*Element, type=C3D8R, elset=Solid\n 101, 11, 12, 13, 14,\n 15, 16, 17, 18\n"
         "*Element, type=C3D4\n 102, 12, 19, 13, 16\n"
         "*Elset, elset=mat_3, generate\n 101, 101, 1\n"
         "*Elset, elset=bottom\n Solid\n"
         "*Surface, name=Floor, type=ELEMENT\n bottom, S1\n 101, S2\n");
    ReadMeshInfo info;
    const HexMesh m = read_mesh(p, info);
    REQUIRE(m.num_hexes() == 1);
    CHECK(m.hexes[0] == Hex{0, 1, 2, 3, 4, 5, 6, 7});
    CHECK(info.skipped_by_type.at("c3d4") == 1);
    CHECK(m.cell_attributes.at("mat") == std::vector<std::int32_t>{3});
    REQUIRE(m.boundary.size() == 2);
    CHECK(m.boundary[0].nodes == m.face(0, 0));
    CHECK(m.boundary[1].face == 1);
    CHECK(m.boundary[0].tag == 1);
}

TEST_CASE("read_mesh: the format is sniffed when the extension is unknown") {
    const HexMesh g = small_grid(2);
    write_mesh(g, tmp_file("sniff.vtu"));
    std::filesystem::copy_file(tmp_file("sniff.vtu"), tmp_file("sniff.dat"), std::filesystem::copy_options::overwrite_existing);
    CHECK(read_mesh(tmp_file("sniff.dat")).hexes == g.hexes);
    save(tmp_file("garbage.dat"), "hello world\n");
    CHECK_THROWS_WITH_AS(read_mesh(tmp_file("garbage.dat")), doctest::Contains("unknown mesh format"), Error);
}

TEST_CASE("read_mesh: bad files give located errors") {
    SUBCASE("missing file") {
        const Error e = read_error(tmp_file("does_not_exist.vtu"));
        CHECK(e.where().file.find("does_not_exist.vtu") != std::string::npos);
    }
    SUBCASE("MSH node count larger than the file") {
        const auto p = tmp_file("huge.msh");
        save(p, "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 999999999999 1 999999999999\n$EndNodes\n");
        const Error e = read_error(p);
        CHECK(e.message().find("does not fit") != std::string::npos);
        CHECK(e.where().line == 5);
    }
    SUBCASE("MSH 2.2 element with an unknown node") {
        const auto p = tmp_file("badnode.msh");
        save(p, "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n1\n1 0 0 0\n$EndNodes\n$Elements\n1\n1 5 2 1 1 1 1 1 1 1 1 1 9\n$EndElements\n");
        CHECK(read_error(p).message().find("unknown node 9") != std::string::npos);
    }
    SUBCASE("MSH 4.0 is refused") {
        const auto p = tmp_file("v40.msh");
        save(p, "$MeshFormat\n4 0 8\n$EndMeshFormat\n");
        CHECK(read_error(p).message().find("not supported") != std::string::npos);
    }
    SUBCASE("MEDIT vertex index out of range, on its line") {
        const auto p = tmp_file("bad.mesh");
        save(p, "MeshVersionFormatted 2\nDimension 3\nVertices\n1\n0 0 0 0\nHexahedra\n1\n1 1 1 1 1 1 1 2 0\nEnd\n");
        const Error e = read_error(p);
        CHECK(e.where().line == 8);
        CHECK(e.message().find("out of range") != std::string::npos);
    }
    SUBCASE("MEDIT 2D") {
        const auto p = tmp_file("bad2d.mesh");
        save(p, "MeshVersionFormatted 2\nDimension 2\nEnd\n");
        CHECK(read_error(p).where().line == 2);
    }
    SUBCASE("Abaqus element with an undefined node") {
        const auto p = tmp_file("badnode.inp");
        save(p, "*NODE\n1, 0, 0, 0\n*ELEMENT, TYPE=C3D8\n1, 1, 1, 1, 1, 1, 1, 1, 5\n");
        CHECK(read_error(p).message().find("undefined node 5") != std::string::npos);
    }
    SUBCASE("Abaqus bad number, on its line") {
        const auto p = tmp_file("badnum.inp");
        save(p, "*NODE\n1, 0, 0, 0\n2, x, 0, 0\n");
        CHECK(read_error(p).where().line == 3);
    }
    SUBCASE("legacy VTK CELL_TYPES count mismatch") {
        const auto p = tmp_file("badtypes.vtk");
        save(p, "# vtk DataFile Version 3.0\nx\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 1 double\n0 0 0\nCELLS 1 2\n1 0\nCELL_TYPES 2\n1 1\n");
        CHECK(read_error(p).where().line == 9);
    }
    SUBCASE("legacy VTK hex corner out of range") {
        const auto p = tmp_file("badcorner.vtk");
        save(p, "# vtk DataFile Version 3.0\nx\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 1 double\n0 0 0\nCELLS 1 9\n8 0 0 0 0 0 0 0 3\nCELL_TYPES 1\n12\n");
        CHECK(read_error(p).message().find("out of range") != std::string::npos);
    }
    SUBCASE("LZ4-compressed VTU is refused with a clear message") {
        const auto p = tmp_file("lz4.vtu");
        save(p, "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" compressor=\"vtkLZ4DataCompressor\"><UnstructuredGrid></UnstructuredGrid></VTKFile>\n");
        CHECK(read_error(p).message().find("compressed") != std::string::npos);
    }
    SUBCASE("VTU PolyData is refused") {
        const auto p = tmp_file("poly.vtu");
        save(p, "<VTKFile type=\"PolyData\"></VTKFile>");
        CHECK(read_error(p).message().find("UnstructuredGrid") != std::string::npos);
    }
    SUBCASE("truncated binary VTU") {
        write_mesh(small_grid(2), tmp_file("trunc.vtu"));
        std::string s = slurp(tmp_file("trunc.vtu"));
        save(tmp_file("trunc.vtu"), s.substr(0, s.size() - 200));
        const Error e = read_error(tmp_file("trunc.vtu"));
        CHECK(e.message().find("past the end") != std::string::npos);
    }
}

TEST_CASE("read_mesh: truncated and corrupted files throw hexgen::Error, never crash") {
    const HexMesh g = small_grid(2);
    WriteOptions asc, m22;
    asc.ascii = true;
    m22.msh_version = 22;
    struct F {
        const char* name;
        WriteOptions o;
    };
    const F files[] = {{"fz_bin.vtu", {}}, {"fz_ascii.vtu", asc}, {"fz_bin.vtk", {}}, {"fz_ascii.vtk", asc}, {"fz_41.msh", {}},
                       {"fz_41a.msh", asc}, {"fz_22.msh", m22},   {"fz.mesh", {}},     {"fz.inp", {}}};
    std::mt19937 rng(7);
    int errors = 0, reads = 0;
    for (const F& f : files) {
        CAPTURE(std::string(f.name));
        write_mesh(g, tmp_file(f.name), f.o);
        const std::string s = slurp(tmp_file(f.name));
        const auto corrupt = tmp_file(std::string("c_") + f.name);
        for (int t = 0; t < 40; ++t) {
            std::string c = s;
            if (t % 2 == 0) {
                c.resize(rng() % c.size());
            } else {
                for (int k = 0; k < 4; ++k) c[rng() % c.size()] = static_cast<char>(rng() % 256);
            }
            save(corrupt, c);
            try {
                const HexMesh r = read_mesh(corrupt);
                ++reads;
                for (const Hex& h : r.hexes)
                    for (Index v : h) REQUIRE((v >= 0 && v < r.num_points()));
            } catch (const Error&) {
                ++errors;
            }
        }
    }
    CHECK(errors > 100);
    MESSAGE("corrupted files: " << errors << " errors, " << reads << " read");
}

// ---------------------------------------------------------------- files written by other tools

TEST_CASE("read_mesh reads VTU and legacy VTK files written by VTK itself") {
    if (!hexgen_test::have_python()) {
        MESSAGE("skipped: python3 not found");
        return;
    }
    const HexMesh g = small_grid(12, true);  // 2197 random points: several zlib blocks, dynamic Huffman codes
    write_mesh(g, tmp_file("vtk_src.vtu"));
    const auto script = tmp_file("vtk_write.py");
    {
        std::ofstream py(script);
        py << "import sys, vtk\n"
              "src, out = sys.argv[1], sys.argv[2]\n"
              "r = vtk.vtkXMLUnstructuredGridReader(); r.SetFileName(src); r.Update()\n"
              "for mode, name in [(0, 'ascii'), (1, 'inline'), (2, 'appended64')]:\n"
              "    w = vtk.vtkXMLUnstructuredGridWriter(); w.SetInputData(r.GetOutput()); w.SetDataMode(mode)\n"
              "    w.SetCompressorTypeToNone(); w.SetFileName(out + '_' + name + '.vtu'); w.Write()\n"
              "w = vtk.vtkXMLUnstructuredGridWriter(); w.SetInputData(r.GetOutput()); w.SetDataModeToAppended()\n"
              "w.EncodeAppendedDataOff(); w.SetCompressorTypeToNone(); w.SetHeaderTypeToUInt32(); w.SetFileName(out + '_raw32.vtu'); w.Write()\n"
              "for mode, name in [(1, 'zlib_inline'), (2, 'zlib_appended64')]:\n"
              "    w = vtk.vtkXMLUnstructuredGridWriter(); w.SetInputData(r.GetOutput()); w.SetDataMode(mode)\n"
              "    w.SetCompressorTypeToZLib(); w.SetFileName(out + '_' + name + '.vtu'); w.Write()\n"
              "w = vtk.vtkXMLUnstructuredGridWriter(); w.SetInputData(r.GetOutput()); w.SetDataModeToAppended(); w.EncodeAppendedDataOff()\n"
              "w.SetCompressorTypeToZLib(); w.SetBlockSize(4096); w.SetFileName(out + '_zlib_raw.vtu'); w.Write()\n"
              "for ft, name in [(1, 'legacy_ascii'), (2, 'legacy_bin')]:\n"
              "    w = vtk.vtkUnstructuredGridWriter(); w.SetInputData(r.GetOutput()); w.SetFileType(ft)\n"
              "    w.SetFileName(out + '_' + name + '.vtk'); w.Write()\n";
    }
    const std::string stem = tmp_file("vtkmade").string();
    REQUIRE(hexgen_test::run(std::string(HEXGEN_PYTHON3) + " \"" + script.string() + "\" \"" + tmp_file("vtk_src.vtu").string() + "\" \"" +
                             stem + "\"") == 0);
    for (const char* suffix_c : {"_ascii.vtu", "_inline.vtu", "_appended64.vtu", "_raw32.vtu", "_zlib_inline.vtu", "_zlib_appended64.vtu",
                                 "_zlib_raw.vtu", "_legacy_ascii.vtk", "_legacy_bin.vtk"}) {
        const std::string suffix = suffix_c;
        CAPTURE(suffix);
        ReadMeshInfo info;
        const HexMesh m = read_mesh(stem + suffix, info);
        CHECK(info.skipped_cells == 0);
        CHECK(m.hexes == g.hexes);
        REQUIRE(m.num_points() == g.num_points());
        double err = 0;
        for (Index i = 0; i < g.num_points(); ++i) err = std::max(err, (m.points[i] - g.points[i]).norm());
        CHECK(err <= (suffix.find("ascii") != std::string::npos ? 1e-6 : 0.0));  // VTK's ascii writers print fewer digits
        CHECK(m.cell_attributes.at("region") == g.cell_attributes.at("region"));
        CHECK(m.cell_attributes.at("level") == g.cell_attributes.at("level"));
    }
    // corrupted compressed data: an Error or a valid mesh, never a crash
    std::mt19937 rng(3);
    int errors = 0;
    for (const char* suffix : {"_zlib_raw.vtu", "_zlib_inline.vtu"}) {
        const std::string s = slurp(stem + suffix);
        const std::size_t body = s.find("<AppendedData") != std::string::npos ? s.find("<AppendedData") : s.find("<Cells>");
        for (int t = 0; t < 30; ++t) {
            std::string c = s;
            for (int k = 0; k < 3; ++k) c[body + rng() % (c.size() - body)] ^= static_cast<char>(1 + rng() % 255);
            save(tmp_file("zlib_corrupt.vtu"), c);
            try {
                const HexMesh r = read_mesh(tmp_file("zlib_corrupt.vtu"));
                for (const Hex& h : r.hexes)
                    for (Index v : h) REQUIRE((v >= 0 && v < r.num_points()));
            } catch (const Error&) {
                ++errors;
            }
        }
    }
    CHECK(errors > 20);
}

TEST_CASE("read_mesh reads files written by meshio") {
    if (!hexgen_test::have_python()) {
        MESSAGE("skipped: python3 not found");
        return;
    }
    const HexMesh g = small_grid(3);
    write_mesh(g, tmp_file("meshio_src.msh"));
    const auto script = tmp_file("meshio_write.py");
    {
        std::ofstream py(script);
        py << "import sys, meshio\n"
              "m = meshio.read(sys.argv[1], file_format='gmsh')\n"
              "out = sys.argv[2]\n"
              "plain = meshio.Mesh(m.points, [c for c in m.cells])\n"
              "meshio.write(out + '.vtu', plain, compression=None)\n"
              "meshio.write(out + '_zlib.vtu', plain)\n"
              "meshio.write(out + '_ascii.vtu', plain, binary=False)\n"
              "meshio.write(out + '.vtk', plain)\n"
              "meshio.write(out + '_ascii.vtk', plain, binary=False)\n"
              "meshio.write(out + '_41.msh', m, file_format='gmsh')\n"
              "meshio.write(out + '_41a.msh', m, file_format='gmsh', binary=False)\n"
              "meshio.write(out + '_22.msh', m, file_format='gmsh22')\n"
              "meshio.write(out + '.mesh', plain)\n"
              "meshio.write(out + '.inp', plain)\n";
    }
    const std::string stem = tmp_file("meshiomade").string();
    REQUIRE(hexgen_test::run(std::string(HEXGEN_PYTHON3) + " \"" + script.string() + "\" \"" + tmp_file("meshio_src.msh").string() +
                             "\" \"" + stem + "\" > /dev/null 2>&1") == 0);
    auto sorted_hexes = [](std::vector<Hex> h) {
        std::sort(h.begin(), h.end());
        return h;
    };
    for (const char* suffix_c : {".vtu", "_zlib.vtu", "_ascii.vtu", ".vtk", "_ascii.vtk", "_41.msh", "_41a.msh", "_22.msh", ".mesh", ".inp"}) {
        const std::string suffix = suffix_c;
        CAPTURE(suffix);
        ReadMeshInfo info;
        const HexMesh m = read_mesh(stem + suffix, info);
        REQUIRE(m.num_points() == g.num_points());
        // meshio regroups the hexes by physical group, so compare them as a set
        CHECK(sorted_hexes(m.hexes) == sorted_hexes(g.hexes));
        double err = 0;
        for (Index i = 0; i < g.num_points(); ++i) err = std::max(err, (m.points[i] - g.points[i]).norm());
        CHECK(err <= 1e-12);
        const std::string& s = suffix;
        if (s.find(".msh") != std::string::npos || s == ".mesh") {
            CHECK(m.boundary.size() == g.boundary.size());
        } else {
            // the boundary quads become plain quad cells: skipped and counted
            CHECK(info.skipped_cells == static_cast<std::int64_t>(g.boundary.size()));
        }
    }
}
