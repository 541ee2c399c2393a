// hexgen/io/detail/mesh_vtu_writer.hpp (private)
// VTK XML UnstructuredGrid (.vtu) writer.
//
// Input: a validated HexMesh, the per-hex cell arrays to emit (Int32 attributes, optional Float64 scaled
// Jacobian) and ascii/binary. Output, into an AtomicFile:
//   binary: every DataArray format="appended", one <AppendedData encoding="raw"> block, each array
//           preceded by its UInt64 byte count (header_type="UInt64"), host byte order; big arrays are
//           written straight from the mesh's memory (points, hexes) so the writer runs at disk speed.
//   ascii:  every DataArray format="ascii" inline, numbers in shortest round-trip form.
// Cells are VTK_HEXAHEDRON (12) only, connectivity/offsets Int32, types UInt8; boundary quads are not
// written (VTU cells are the hexes).
#pragma once
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "mesh_common.hpp"
#include "mesh_output.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail::mesh_io {

inline std::string xml_escape(std::string_view s) {
    std::string r;
    for (char c : s) {
        switch (c) {
            case '&': r += "&amp;"; break;
            case '<': r += "&lt;"; break;
            case '>': r += "&gt;"; break;
            case '"': r += "&quot;"; break;
            case '\'': r += "&apos;"; break;
            default: r += c;
        }
    }
    return r;
}

inline void write_vtu(const HexMesh& m, const std::vector<CellArray>& cells, bool ascii, AtomicFile& file) {
    OutBuffer out(file);
    const std::size_t np = m.points.size(), nh = m.hexes.size();
    out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\""
        << (host_little_endian ? "LittleEndian" : "BigEndian") << "\" header_type=\"UInt64\">\n"
        << "  <UnstructuredGrid>\n    <Piece NumberOfPoints=\"" << np << "\" NumberOfCells=\"" << nh << "\">\n";

    std::uint64_t offset = 0;  // running offset in the appended block
    auto open_array = [&](const char* type, std::string_view name, int comps, std::uint64_t bytes) {
        out << "        <DataArray type=\"" << type << "\" Name=\"" << xml_escape(name) << "\"";
        if (comps != 1) out << " NumberOfComponents=\"" << comps << "\"";
        if (ascii) {
            out << " format=\"ascii\">\n";
        } else {
            out << " format=\"appended\" offset=\"" << offset << "\"/>\n";
            offset += 8 + bytes;
        }
    };
    auto close_array = [&] {
        if (ascii) out << "\n        </DataArray>\n";
    };

    // Points
    out << "      <Points>\n";
    open_array("Float64", "Points", 3, np * 24);
    if (ascii) {
        for (std::size_t i = 0; i < np; ++i) {
            const Point& p = m.points[i];
            out << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
            out.maybe_flush();
        }
    }
    close_array();
    out << "      </Points>\n      <Cells>\n";
    open_array("Int32", "connectivity", 1, nh * 32);
    if (ascii) {
        for (std::size_t h = 0; h < nh; ++h) {
            const Hex& c = m.hexes[h];
            for (int k = 0; k < 8; ++k) out << c[k] << (k == 7 ? '\n' : ' ');
            out.maybe_flush();
        }
    }
    close_array();
    open_array("Int32", "offsets", 1, nh * 4);
    if (ascii) {
        for (std::size_t h = 0; h < nh; ++h) {
            out << std::int64_t(8 * (h + 1)) << ((h % 16 == 15) ? '\n' : ' ');
            out.maybe_flush();
        }
    }
    close_array();
    open_array("UInt8", "types", 1, nh);
    if (ascii) {
        for (std::size_t h = 0; h < nh; ++h) {
            out << ((h % 32 == 31) ? "12\n" : "12 ");
            out.maybe_flush();
        }
    }
    close_array();
    out << "      </Cells>\n";
    if (!cells.empty()) {
        out << "      <CellData>\n";
        for (const CellArray& a : cells) {
            open_array(a.integer ? "Int32" : "Float64", a.name, 1, nh * (a.integer ? 4 : 8));
            if (ascii) {
                for (std::size_t h = 0; h < nh; ++h) {
                    if (a.integer)
                        out << a.ints[h];
                    else
                        out << a.reals[h];
                    out << ((h % 16 == 15) ? '\n' : ' ');
                    out.maybe_flush();
                }
            }
            close_array();
        }
        out << "      </CellData>\n";
    }
    out << "    </Piece>\n  </UnstructuredGrid>\n";
    if (!ascii) {
        out << "  <AppendedData encoding=\"raw\">\n   _";
        auto block = [&](const void* data, std::uint64_t bytes) {
            out.raw(bytes);
            out.write_direct(data, bytes);
        };
        block(m.points.data(), np * 24);
        static_assert(sizeof(Point) == 24 && sizeof(Hex) == 32, "points and hexes must be packed");
        block(m.hexes.data(), nh * 32);
        {
            out.raw(std::uint64_t(nh * 4));
            std::vector<std::int32_t> tmp;
            tmp.reserve(std::min<std::size_t>(nh, 1 << 20));
            for (std::size_t h = 0; h < nh;) {
                tmp.clear();
                const std::size_t e = std::min(nh, h + (std::size_t(1) << 20));
                for (; h < e; ++h) tmp.push_back(static_cast<std::int32_t>(8 * (h + 1)));
                out.write_direct(tmp.data(), tmp.size() * 4);
            }
        }
        {
            out.raw(std::uint64_t(nh));
            const std::vector<std::uint8_t> types(std::min<std::size_t>(nh, 1 << 20), 12);
            for (std::size_t h = 0; h < nh; h += types.size())
                out.write_direct(types.data(), std::min(types.size(), nh - h));
        }
        for (const CellArray& a : cells) {
            if (a.integer)
                block(a.ints, nh * 4);
            else
                block(a.reals, nh * 8);
        }
        out << "\n  </AppendedData>\n";
    }
    out << "</VTKFile>\n";
    out.flush();
}

}  // namespace detail::mesh_io
HEXGEN_NAMESPACE_END
