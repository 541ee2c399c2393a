// hexgen/io/detail/mesh_vtk_writer.hpp (private)
// Legacy VTK (.vtk, "# vtk DataFile Version 3.0") UNSTRUCTURED_GRID writer.
//
// Input: a validated HexMesh, its per-hex arrays (Int32 attributes as "SCALARS name int 1", the scaled
// Jacobian as "SCALARS name double 1") and ascii/binary. Output into an AtomicFile: POINTS double, CELLS in
// the classic "8 i0 .. i7" list form, CELL_TYPES 12, CELL_DATA. BINARY data is big-endian as the format
// requires. Array names have white space replaced by '_' (the legacy format cannot hold it).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "mesh_common.hpp"
#include "mesh_output.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail::mesh_io {

inline std::string legacy_vtk_name(const std::string& s) {
    std::string r = s;
    for (char& c : r)
        if (c == ' ' || c == '\t' || c == '\n' || c == '\r') c = '_';
    return r;
}

inline void write_vtk_legacy(const HexMesh& m, const std::vector<CellArray>& cells, bool ascii, AtomicFile& file) {
    OutBuffer out(file);
    const std::size_t np = m.points.size(), nh = m.hexes.size();
    out << "# vtk DataFile Version 3.0\nhexgen hex mesh\n" << (ascii ? "ASCII" : "BINARY") << "\nDATASET UNSTRUCTURED_GRID\n";
    out << "POINTS " << np << " double\n";
    if (ascii) {
        for (const Point& p : m.points) {
            out << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
            out.maybe_flush();
        }
    } else {
        for (const Point& p : m.points) {
            out.big_endian(p.x()).big_endian(p.y()).big_endian(p.z());
        }
        out << '\n';
    }
    out << "CELLS " << nh << ' ' << nh * 9 << '\n';
    if (ascii) {
        for (const Hex& c : m.hexes) {
            out << '8';
            for (int k = 0; k < 8; ++k) out << ' ' << c[k];
            out << '\n';
            out.maybe_flush();
        }
    } else {
        for (const Hex& c : m.hexes) {
            out.big_endian(std::int32_t(8));
            for (int k = 0; k < 8; ++k) out.big_endian(std::int32_t(c[k]));
        }
        out << '\n';
    }
    out << "CELL_TYPES " << nh << '\n';
    if (ascii) {
        for (std::size_t h = 0; h < nh; ++h) {
            out << "12\n";
            out.maybe_flush();
        }
    } else {
        for (std::size_t h = 0; h < nh; ++h) out.big_endian(std::int32_t(12));
        out << '\n';
    }
    if (!cells.empty()) {
        out << "CELL_DATA " << nh << '\n';
        for (const CellArray& a : cells) {
            out << "SCALARS " << legacy_vtk_name(a.name) << (a.integer ? " int 1\n" : " double 1\n") << "LOOKUP_TABLE default\n";
            for (std::size_t h = 0; h < nh; ++h) {
                if (ascii) {
                    if (a.integer)
                        out << a.ints[h] << '\n';
                    else
                        out << a.reals[h] << '\n';
                    out.maybe_flush();
                } else if (a.integer) {
                    out.big_endian(a.ints[h]);
                } else {
                    out.big_endian(a.reals[h]);
                }
            }
            if (!ascii) out << '\n';
        }
    }
    out.flush();
}

}  // namespace detail::mesh_io
HEXGEN_NAMESPACE_END
