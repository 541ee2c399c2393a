// hexgen/io/detail/mesh_vtk_reader.hpp (private)
// Legacy VTK (.vtk) UNSTRUCTURED_GRID reader, ASCII and BINARY (big-endian).
//
// Input: the file's bytes. Understands the classic CELLS list ("n i0 .. i(n-1)" per cell, versions <= 4.2)
// and the version 5.x OFFSETS / CONNECTIVITY form, CELL_TYPES, and in CELL_DATA / POINT_DATA the sections
// SCALARS (+ LOOKUP_TABLE), FIELD, VECTORS, NORMALS, TENSORS, TEXTURE_COORDINATES, COLOR_SCALARS,
// LOOKUP_TABLE and METADATA (skipped unless they are integer cell arrays). Output: a HexMesh with the hex
// cells (12, and voxels 11 reordered), skipped cells counted by type, and every single-component integer
// cell array (SCALARS or FIELD) as a cell attribute; float arrays are dropped.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "mesh_input.hpp"
#include "mesh_vtk_common.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail::mesh_io {

struct LegacyVtk {
    MeshCursor& cur;
    bool binary;

    /// Reads count values of the given type into out (or skips them when out is null).
    template <class T>
    void values(std::uint64_t count, VtkType type, std::vector<T>* out, const char* what) {
        if (type == VtkType::invalid) cur.fail(std::string("unknown data type for ") + what);
        const std::size_t ts = vtk_type_size(type);
        if (binary) {
            cur.check_count(static_cast<std::int64_t>(count), ts, what, true);
            if (out) {
                out->resize(count);
                convert_values(cur.pos(), count, type, host_little_endian, out->data());
            }
            cur.skip_bytes(count * ts);
        } else {
            cur.check_count(static_cast<std::int64_t>(count), 2, what);
            if (out) out->resize(count);
            for (std::uint64_t i = 0; i < count; ++i) {
                if (vtk_type_is_integer(type)) {
                    const auto v = cur.integer<std::int64_t>(what);
                    if (out) (*out)[i] = static_cast<T>(v);
                } else {
                    const double v = cur.real(what);
                    if (out) (*out)[i] = static_cast<T>(v);
                }
            }
        }
    }
    void skip_values(std::uint64_t count, VtkType type, const char* what) { values<double>(count, type, nullptr, what); }

    /// Moves to the start of the next line (where binary data begins).
    void end_of_header_line() { cur.skip_line(); }
};

inline HexMesh read_vtk_legacy(const std::vector<char>& bytes, const std::string& file, ReadStats& stats) {
    MeshCursor cur(bytes.data(), bytes.data() + bytes.size(), file);
    stats.format = "vtk";
    const std::string_view head = cur.line();
    if (head.rfind("# vtk DataFile Version", 0) != 0) cur.fail("not a legacy VTK file (no \"# vtk DataFile Version\" header)", cur.begin());
    cur.skip_line();  // title
    const std::string_view mode = cur.token();
    LegacyVtk in{cur, false};
    if (iequals(mode, "BINARY"))
        in.binary = true;
    else if (!iequals(mode, "ASCII"))
        cur.fail("expected ASCII or BINARY");
    stats.binary = in.binary;
    if (!iequals(cur.token(), "DATASET")) cur.fail("expected DATASET");
    const std::string_view ds = cur.token();
    if (!iequals(ds, "UNSTRUCTURED_GRID")) cur.fail("DATASET " + std::string(ds) + " is not UNSTRUCTURED_GRID");

    HexMesh mesh;
    HexCollector collect;
    std::vector<std::int64_t> offsets, conn, types, ivalues;
    std::int64_t num_cells = -1;
    bool have_points = false;

    // Reads or skips the arrays of a FIELD section; integer single-component arrays of cell size are kept.
    auto field = [&](bool cell_section) {
        const auto n = cur.integer<std::int64_t>("a FIELD array count");
        cur.check_count(n, 4, "FIELD array");
        for (std::int64_t k = 0; k < n; ++k) {
            std::string name(cur.token());
            if (name == "METADATA") {  // belongs to the previous array
                cur.skip_line();
                while (!cur.at_end() && !cur.line().empty()) {}
                --k;
                continue;
            }
            const auto comps = cur.integer<std::int64_t>("a component count");
            const auto tuples = cur.integer<std::int64_t>("a tuple count");
            const VtkType t = parse_vtk_type(cur.token());
            in.end_of_header_line();
            if (comps < 0 || tuples < 0) cur.fail("negative FIELD array size");
            const std::uint64_t count = static_cast<std::uint64_t>(comps) * static_cast<std::uint64_t>(tuples);
            if (cell_section && comps == 1 && tuples == num_cells && vtk_type_is_integer(t)) {
                in.values(count, t, &ivalues, "a FIELD value");
                collect.take_attribute(mesh, name, ivalues);
            } else {
                in.skip_values(count, t, "a FIELD value");
            }
        }
    };

    // Reads the attribute sections of CELL_DATA (cell = true) or POINT_DATA.
    auto data_section = [&](bool cell, std::int64_t n) {
        for (;;) {
            const char* at = (cur.skip_space(), cur.pos());
            const std::string_view kw = cur.peek_token();
            if (kw.empty()) return;
            const std::string k = to_lower(kw);
            if (k == "scalars") {
                cur.token();
                std::string name(cur.token());
                const VtkType t = parse_vtk_type(cur.token());
                cur.skip_blanks();
                std::int64_t comps = 1;
                if (cur.pos() < cur.end() && *cur.pos() != '\n') comps = cur.integer<std::int64_t>("a component count");
                in.end_of_header_line();
                if (iequals(cur.peek_token(), "LOOKUP_TABLE")) cur.skip_line();
                const std::uint64_t count = static_cast<std::uint64_t>(n) * static_cast<std::uint64_t>(std::max<std::int64_t>(comps, 0));
                if (cell && comps == 1 && vtk_type_is_integer(t)) {
                    in.values(count, t, &ivalues, "a SCALARS value");
                    collect.take_attribute(mesh, name, ivalues);
                } else {
                    in.skip_values(count, t, "a SCALARS value");
                }
            } else if (k == "field") {
                cur.token();
                cur.token();  // name
                field(cell);
            } else if (k == "vectors" || k == "normals" || k == "tensors" || k == "tensors6") {
                cur.token();
                cur.token();
                const VtkType t = parse_vtk_type(cur.token());
                in.end_of_header_line();
                const int comps = k == "tensors" ? 9 : k == "tensors6" ? 6 : 3;
                in.skip_values(static_cast<std::uint64_t>(n) * comps, t, "a vector value");
            } else if (k == "texture_coordinates") {
                cur.token();
                cur.token();
                const auto dim = cur.integer<std::int64_t>("a dimension");
                const VtkType t = parse_vtk_type(cur.token());
                in.end_of_header_line();
                in.skip_values(static_cast<std::uint64_t>(n) * static_cast<std::uint64_t>(std::max<std::int64_t>(dim, 0)), t, "a texture coordinate");
            } else if (k == "color_scalars") {
                cur.token();
                cur.token();
                const auto nv = cur.integer<std::int64_t>("a component count");
                in.end_of_header_line();
                in.skip_values(static_cast<std::uint64_t>(n) * static_cast<std::uint64_t>(std::max<std::int64_t>(nv, 0)),
                               in.binary ? VtkType::u8 : VtkType::f32, "a color value");
            } else if (k == "lookup_table") {
                cur.token();
                cur.token();
                const auto sz = cur.integer<std::int64_t>("a table size");
                in.end_of_header_line();
                in.skip_values(static_cast<std::uint64_t>(std::max<std::int64_t>(sz, 0)) * 4, in.binary ? VtkType::u8 : VtkType::f32, "a table value");
            } else if (k == "metadata") {
                cur.skip_line();
                while (!cur.at_end() && !cur.line().empty()) {}
            } else {
                (void)at;
                return;  // next top-level section
            }
        }
    };

    for (;;) {
        const char* at = (cur.skip_space(), cur.pos());
        const std::string_view kw = cur.token();
        if (kw.empty()) break;
        const std::string k = to_lower(kw);
        if (k == "points") {
            const auto n = cur.integer<std::int64_t>("a point count");
            const VtkType t = parse_vtk_type(cur.token());
            in.end_of_header_line();
            cur.check_count(n, in.binary ? vtk_type_size(t) * 3 : 6, "point");
            std::vector<double> c;
            in.values(static_cast<std::uint64_t>(n) * 3, t, &c, "a point coordinate");
            mesh.points.resize(static_cast<std::size_t>(n));
            if (n) std::memcpy(static_cast<void*>(mesh.points.data()), c.data(), c.size() * sizeof(double));
            have_points = true;
        } else if (k == "cells") {
            const auto n = cur.integer<std::int64_t>("a cell count");
            const auto size = cur.integer<std::int64_t>("a cell list size");
            in.end_of_header_line();
            if (n < 0 || size < 0) cur.fail("negative CELLS sizes", at);
            if (iequals(cur.peek_token(), "OFFSETS")) {  // version 5
                cur.token();
                const VtkType ot = parse_vtk_type(cur.token());
                in.end_of_header_line();
                in.values(static_cast<std::uint64_t>(n), ot, &offsets, "a cell offset");
                if (!iequals(cur.token(), "CONNECTIVITY")) cur.fail("expected CONNECTIVITY");
                const VtkType ct = parse_vtk_type(cur.token());
                in.end_of_header_line();
                in.values(static_cast<std::uint64_t>(size), ct, &conn, "a cell corner index");
                num_cells = n > 0 ? n - 1 : 0;
                if (n > 0 && offsets[0] != 0) cur.fail("OFFSETS must start at 0", at);
            } else {
                std::vector<std::int64_t> list;
                in.values(static_cast<std::uint64_t>(size), VtkType::i32, &list, "a cell list value");
                offsets.assign(1, 0);
                conn.clear();
                conn.reserve(static_cast<std::size_t>(size));
                std::size_t p = 0;
                for (std::int64_t c = 0; c < n; ++c) {
                    if (p >= list.size()) cur.fail("CELLS list is shorter than its " + std::to_string(n) + " cells", at);
                    const std::int64_t m = list[p++];
                    if (m < 0 || static_cast<std::uint64_t>(m) > list.size() - p) cur.fail("CELLS entry " + std::to_string(c) + " runs past the list", at);
                    conn.insert(conn.end(), list.begin() + static_cast<std::ptrdiff_t>(p), list.begin() + static_cast<std::ptrdiff_t>(p + m));
                    p += static_cast<std::size_t>(m);
                    offsets.push_back(static_cast<std::int64_t>(conn.size()));
                }
                num_cells = n;
            }
        } else if (k == "cell_types") {
            const auto n = cur.integer<std::int64_t>("a cell count");
            in.end_of_header_line();
            if (n != num_cells) cur.fail("CELL_TYPES count " + std::to_string(n) + " differs from CELLS count " + std::to_string(num_cells), at);
            in.values(static_cast<std::uint64_t>(n), VtkType::i32, &types, "a cell type");
            const std::int64_t np = mesh.num_points();
            mesh.hexes.reserve(static_cast<std::size_t>(n));
            for (std::int64_t c = 0; c < n; ++c) {
                const std::int64_t lo = offsets[c], hi = offsets[c + 1];
                if (lo < 0 || hi < lo || hi > static_cast<std::int64_t>(conn.size())) cur.fail("bad cell offsets", at);
                collect.add(mesh, static_cast<std::size_t>(c), types[c], conn.data() + lo, hi - lo, np, cur, false);
            }
        } else if (k == "cell_data") {
            const auto n = cur.integer<std::int64_t>("a cell count");
            if (n != num_cells) cur.fail("CELL_DATA count differs from the number of cells", at);
            data_section(true, n);
        } else if (k == "point_data") {
            const auto n = cur.integer<std::int64_t>("a point count");
            data_section(false, n);
        } else if (k == "field") {
            cur.token();
            field(false);
        } else if (k == "metadata") {
            cur.skip_line();
            while (!cur.at_end() && !cur.line().empty()) {}
        } else {
            cur.fail("unexpected keyword \"" + std::string(kw) + "\"", at);
        }
    }
    if (!have_points && num_cells > 0) cur.fail("no POINTS section");
    stats.skipped = collect.skipped;
    return mesh;
}

}  // namespace detail::mesh_io
HEXGEN_NAMESPACE_END
