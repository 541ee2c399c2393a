// hexgen/io/detail/surface_ply.hpp
// PLY surface reader: ascii, binary_little_endian and binary_big_endian.
//
// Scalar types char/uchar/short/ushort/int/uint/float/double and their int8..float64 aliases; list
// properties with any integer count type and any index type. The vertex element supplies x, y, z
// (any type, any position among other properties); the face element supplies vertex_indices or
// vertex_index (polygons fan-triangulated, source_polygon = face index); an optional tristrips element
// (vertex_indices list, -1 restarts a strip, triangles with a repeated index are dropped) adds strip
// triangles numbered after the faces. Other elements and properties are skipped, lists included.
// comment / obj_info lines are ignored. Element counts are checked against the remaining bytes before
// anything is allocated. Errors name the file and the header line, data line (ascii) or byte offset.
#pragma once
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "surface_common.hpp"
#include "text_scanner.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail {

enum class PlyType : std::uint8_t { none, i8, u8, i16, u16, i32, u32, f32, f64, i64, u64 };

inline PlyType ply_type(std::string_view t) {
    if (t == "char" || t == "int8") return PlyType::i8;
    if (t == "uchar" || t == "uint8") return PlyType::u8;
    if (t == "short" || t == "int16") return PlyType::i16;
    if (t == "ushort" || t == "uint16") return PlyType::u16;
    if (t == "int" || t == "int32") return PlyType::i32;
    if (t == "uint" || t == "uint32") return PlyType::u32;
    if (t == "float" || t == "float32") return PlyType::f32;
    if (t == "double" || t == "float64") return PlyType::f64;
    if (t == "int64") return PlyType::i64;  // not in the original spec, written by some tools
    if (t == "uint64") return PlyType::u64;
    return PlyType::none;
}
inline std::size_t ply_size(PlyType t) {
    switch (t) {
        case PlyType::i8:
        case PlyType::u8: return 1;
        case PlyType::i16:
        case PlyType::u16: return 2;
        case PlyType::i32:
        case PlyType::u32:
        case PlyType::f32: return 4;
        case PlyType::f64:
        case PlyType::i64:
        case PlyType::u64: return 8;
        default: return 0;
    }
}
inline bool ply_is_float(PlyType t) { return t == PlyType::f32 || t == PlyType::f64; }

struct PlyProperty {
    std::string name;
    PlyType type = PlyType::none;        ///< value type (list item type for lists)
    PlyType count_type = PlyType::none;  ///< none for scalars
    bool is_list() const { return count_type != PlyType::none; }
};
struct PlyElement {
    std::string name;
    std::int64_t count = 0;
    std::int64_t header_line = 0;
    std::vector<PlyProperty> props;
    /// Smallest number of bytes one binary item can take (lists counted as their count field).
    std::size_t min_binary_size() const {
        std::size_t s = 0;
        for (const auto& p : props) s += p.is_list() ? ply_size(p.count_type) : ply_size(p.type);
        return s;
    }
    bool fixed_size() const {
        for (const auto& p : props)
            if (p.is_list()) return false;
        return true;
    }
};

enum class PlyFormat { ascii, binary_le, binary_be };

struct PlyHeader {
    PlyFormat format = PlyFormat::ascii;
    std::vector<PlyElement> elements;
    std::size_t data_offset = 0;  ///< first byte after "end_header\n"
    std::int64_t data_line = 0;   ///< line number of the first data line
};

inline PlyHeader parse_ply_header(std::string_view bytes, std::string_view name) {
    PlyHeader h;
    TextScanner s(bytes, name);
    if (s.token() != "ply") s.fail("not a PLY file (the first line must be 'ply')");
    if (!s.at_eol()) s.fail("unexpected text after 'ply'");
    s.next_line();
    bool have_format = false;
    while (true) {
        if (s.eof()) s.fail("unexpected end of file in the PLY header (no 'end_header')");
        std::string_view kw = s.token();
        if (kw.empty()) {
            s.next_line();
            continue;
        }
        if (kw == "comment" || kw == "obj_info") {
            s.next_line();
            continue;
        }
        if (kw == "format") {
            std::string_view f = s.token();
            if (f == "ascii") h.format = PlyFormat::ascii;
            else if (f == "binary_little_endian") h.format = PlyFormat::binary_le;
            else if (f == "binary_big_endian") h.format = PlyFormat::binary_be;
            else s.fail("unknown PLY format '" + std::string(f.substr(0, 32)) + "'");
            std::string_view v = s.token();
            if (v != "1.0" && v != "1") s.fail("unsupported PLY version '" + std::string(v.substr(0, 16)) + "'");
            have_format = true;
        } else if (kw == "element") {
            PlyElement e;
            e.name = std::string(s.token());
            if (e.name.empty()) s.fail("element without a name");
            e.header_line = s.line();
            std::int64_t n = 0;
            if (!s.parse_int(n) || n < 0) s.fail("element '" + e.name + "' has no valid count" + s.describe_here());
            e.count = n;
            h.elements.push_back(std::move(e));
        } else if (kw == "property") {
            if (h.elements.empty()) s.fail("property before any element");
            PlyProperty p;
            std::string_view t = s.token();
            if (t == "list") {
                const std::string_view ct = s.token();
                p.count_type = ply_type(ct);
                if (p.count_type == PlyType::none || ply_is_float(p.count_type))
                    s.fail("list count type must be an integer type (found '" + std::string(ct.substr(0, 24)) + "')");
                t = s.token();
            }
            p.type = ply_type(t);
            if (p.type == PlyType::none) s.fail("unknown property type '" + std::string(t.substr(0, 24)) + "'");
            p.name = std::string(s.token());
            if (p.name.empty()) s.fail("property without a name");
            h.elements.back().props.push_back(std::move(p));
        } else if (kw == "end_header") {
            if (!have_format) s.fail("no 'format' line in the PLY header");
            // data starts right after this line's newline
            s.rest_of_line();
            if (s.eof()) {
                h.data_offset = bytes.size();
            } else {
                s.advance(1);
                h.data_offset = s.offset();
            }
            h.data_line = s.line() + 1;
            return h;
        } else {
            s.fail("unknown PLY header keyword '" + std::string(kw.substr(0, 24)) + "'");
        }
        if (!s.at_eol()) s.fail("unexpected text at the end of a PLY header line" + s.describe_here());
        s.next_line();
    }
}

/// Reads one scalar of type t as double / as int64 (binary).
inline double ply_get_double(ByteReader& r, PlyType t) {
    switch (t) {
        case PlyType::i8: return r.get<std::int8_t>();
        case PlyType::u8: return r.get<std::uint8_t>();
        case PlyType::i16: return r.get<std::int16_t>();
        case PlyType::u16: return r.get<std::uint16_t>();
        case PlyType::i32: return r.get<std::int32_t>();
        case PlyType::u32: return r.get<std::uint32_t>();
        case PlyType::f32: return r.get<float>();
        case PlyType::f64: return r.get<double>();
        case PlyType::i64: return static_cast<double>(r.get<std::int64_t>());
        case PlyType::u64: return static_cast<double>(r.get<std::uint64_t>());
        default: return 0.0;
    }
}
/// Reads an integer-valued scalar; returns false when a float value is not an integer.
inline bool ply_get_int(ByteReader& r, PlyType t, std::int64_t& out) {
    switch (t) {
        case PlyType::i8: out = r.get<std::int8_t>(); return true;
        case PlyType::u8: out = r.get<std::uint8_t>(); return true;
        case PlyType::i16: out = r.get<std::int16_t>(); return true;
        case PlyType::u16: out = r.get<std::uint16_t>(); return true;
        case PlyType::i32: out = r.get<std::int32_t>(); return true;
        case PlyType::u32: out = r.get<std::uint32_t>(); return true;
        case PlyType::i64: out = r.get<std::int64_t>(); return true;
        case PlyType::u64: {
            const std::uint64_t u = r.get<std::uint64_t>();
            out = u > static_cast<std::uint64_t>(INT64_MAX) ? -2 : static_cast<std::int64_t>(u);  // -2: out of range
            return true;
        }
        default: {
            const double d = ply_get_double(r, t);
            if (!(d >= -9.0e15 && d <= 9.0e15) || d != static_cast<double>(static_cast<std::int64_t>(d))) return false;
            out = static_cast<std::int64_t>(d);
            return true;
        }
    }
}

/// What a property means to the surface reader.
enum class PlyRole : std::uint8_t { skip, x, y, z, indices };

struct PlySurfaceBuilder {
    SurfaceMesh m;
    std::vector<Index> poly;
    Index polygon = 0;
    std::int64_t num_vertices_declared = 0;
};

inline std::vector<PlyRole> ply_roles(const PlyElement& e, bool& is_vertex, bool& is_face, bool& is_strip) {
    std::vector<PlyRole> roles(e.props.size(), PlyRole::skip);
    is_vertex = e.name == "vertex";
    is_face = e.name == "face";
    is_strip = e.name == "tristrips";
    for (std::size_t i = 0; i < e.props.size(); ++i) {
        const auto& p = e.props[i];
        if (is_vertex && !p.is_list()) {
            if (p.name == "x") roles[i] = PlyRole::x;
            if (p.name == "y") roles[i] = PlyRole::y;
            if (p.name == "z") roles[i] = PlyRole::z;
        }
        if ((is_face || is_strip) && p.is_list() && (p.name == "vertex_indices" || p.name == "vertex_index"))
            roles[i] = PlyRole::indices;
    }
    return roles;
}

/// Reserves room for the `count` items of a vertex or face element before they are read.
inline void ply_reserve(PlySurfaceBuilder& b, std::int64_t count, bool is_vertex, bool is_face) {
    if (is_vertex) b.m.points.reserve(static_cast<std::size_t>(count));
    if (is_face) {
        b.m.triangles.reserve(b.m.triangles.size() + static_cast<std::size_t>(count));
        b.m.source_polygon.reserve(b.m.triangles.capacity());
    }
}

/// Adds the triangles of a polygon (face) or of a strip to the builder. loc(msg) throws a located Error.
template <class Fail>
void ply_emit(PlySurfaceBuilder& b, bool strip, std::int64_t item, Fail&& fail) {
    auto& poly = b.poly;
    if (!strip) {
        if (poly.size() < 3) fail("face with " + std::to_string(poly.size()) + " vertices (at least 3 needed)");
        add_fan(b.m, poly.data(), poly.size(), b.polygon++);
        return;
    }
    // strip: -1 (stored as invalid_index) restarts; alternate orientation; drop degenerate triangles
    std::size_t start = 0;
    for (std::size_t i = 0; i <= poly.size(); ++i) {
        if (i == poly.size() || poly[i] == invalid_index) {
            for (std::size_t j = start; j + 2 < i; ++j) {
                const std::size_t k = j - start;
                Tri t = (k % 2 == 0) ? Tri{poly[j], poly[j + 1], poly[j + 2]} : Tri{poly[j + 1], poly[j], poly[j + 2]};
                if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
                b.m.triangles.push_back(t);
                b.m.source_polygon.push_back(b.polygon++);
            }
            start = i + 1;
        }
    }
    (void)item;
}

inline SurfaceMesh parse_ply(std::string_view bytes, std::string_view name) {
    if (bytes.empty()) fail_file(name, "empty file");
    const PlyHeader h = parse_ply_header(bytes, name);
    PlySurfaceBuilder b;
    bool have_vertex = false, have_faces = false;
    for (const auto& e : h.elements) {
        if (e.name == "vertex") {
            if (have_vertex) fail_at_line(name, e.header_line, "more than one 'vertex' element");
            have_vertex = true;
            bool hx = false, hy = false, hz = false;
            for (const auto& p : e.props) {
                hx |= (p.name == "x" && !p.is_list());
                hy |= (p.name == "y" && !p.is_list());
                hz |= (p.name == "z" && !p.is_list());
            }
            if (!(hx && hy && hz)) fail_at_line(name, e.header_line, "the 'vertex' element lacks x, y or z");
            if (e.count > max_index_count) fail_at_line(name, e.header_line, "too many vertices for hexgen::Index");
            b.num_vertices_declared = e.count;
        }
        if (e.name == "face" || e.name == "tristrips") {
            bool hi = false;
            for (const auto& p : e.props) hi |= p.is_list() && (p.name == "vertex_indices" || p.name == "vertex_index");
            if (!hi && e.count > 0)
                fail_at_line(name, e.header_line, "the '" + e.name + "' element has no vertex_indices list");
            have_faces = true;
        }
    }
    if (!have_vertex) fail_file(name, "the PLY file has no 'vertex' element");
    if (!have_faces) fail_file(name, "the PLY file has no 'face' element");

    const std::int64_t nv = b.num_vertices_declared;
    auto check_index = [&](std::int64_t v, bool strip, auto&& fail) {
        if (strip && v == -1) return invalid_index;
        if (v < 0 || v >= nv)
            fail("vertex index " + std::to_string(v) + " is out of range (" + std::to_string(nv) + " vertices)");
        return static_cast<Index>(v);
    };

    if (h.format == PlyFormat::ascii) {
        TextScanner s(bytes.substr(h.data_offset), name);
        // line numbers continue from the header
        struct LineShift {
            std::int64_t base;
        } shift{h.data_line - 1};
        auto fail_here = [&](const std::string& msg, std::int64_t item) -> void {
            fail_at_line(name, s.line() + shift.base, msg, item);
        };
        for (const auto& e : h.elements) {
            if (e.props.empty()) continue;  // items without properties take no bytes
            // each ascii item takes at least 2 bytes per property ("0 "); compare without overflow
            const std::uint64_t item_bytes = 2 * std::uint64_t(e.props.size());
            if (std::uint64_t(e.count) > (std::uint64_t(s.remaining()) + 1) / item_bytes)
                fail_at_line(name, e.header_line,
                             "element '" + e.name + "' declares " + std::to_string(e.count) +
                                 " items, which cannot fit in the remaining " + std::to_string(s.remaining()) +
                                 " bytes of data");
            bool is_vertex, is_face, is_strip;
            const auto roles = ply_roles(e, is_vertex, is_face, is_strip);
            ply_reserve(b, e.count, is_vertex, is_face);
            for (std::int64_t i = 0; i < e.count; ++i) {
                double xyz[3] = {0, 0, 0};
                for (std::size_t k = 0; k < e.props.size(); ++k) {
                    const auto& p = e.props[k];
                    s.skip_space();
                    if (s.eof()) fail_here("unexpected end of data in element '" + e.name + "'", i);
                    if (p.is_list()) {
                        std::int64_t n = 0;
                        if (!s.parse_int(n) || n < 0)
                            fail_here("expected a list count for '" + p.name + "'" + s.describe_here(), i);
                        if (static_cast<std::uint64_t>(n) * 2 > s.remaining() + 1)
                            fail_here("list '" + p.name + "' declares " + std::to_string(n) +
                                          " entries, more than the remaining bytes can hold",
                                      i);
                        if (roles[k] == PlyRole::indices) b.poly.clear();
                        for (std::int64_t j = 0; j < n; ++j) {
                            s.skip_space();
                            if (roles[k] == PlyRole::indices) {
                                std::int64_t v;
                                if (!s.parse_int(v)) fail_here("expected a vertex index" + s.describe_here(), i);
                                b.poly.push_back(check_index(v, is_strip, [&](const std::string& m) { fail_here(m, i); }));
                            } else {
                                double d;
                                if (!s.parse_double(d)) fail_here("expected a number" + s.describe_here(), i);
                            }
                        }
                        if (roles[k] == PlyRole::indices)
                            ply_emit(b, is_strip, i, [&](const std::string& m) { fail_here(m, i); });
                    } else {
                        double d;
                        if (!s.parse_double(d)) fail_here("expected a number for '" + p.name + "'" + s.describe_here(), i);
                        if (roles[k] == PlyRole::x) xyz[0] = d;
                        if (roles[k] == PlyRole::y) xyz[1] = d;
                        if (roles[k] == PlyRole::z) xyz[2] = d;
                    }
                }
                if (is_vertex) {
                    if (!finite3(xyz[0], xyz[1], xyz[2]))
                        fail_here("vertex coordinate is not finite (NaN or Inf)", i);
                    b.m.points.emplace_back(xyz[0], xyz[1], xyz[2]);
                }
            }
        }
    } else {
        ByteReader r(bytes, name, h.format == PlyFormat::binary_be, h.data_offset);
        for (const auto& e : h.elements) {
            const std::size_t item_min = e.min_binary_size();
            if (item_min > 0 && static_cast<std::uint64_t>(e.count) > r.remaining() / item_min)
                fail_at_byte(name, r.offset(),
                             "element '" + e.name + "' declares " + std::to_string(e.count) + " items of at least " +
                                 std::to_string(item_min) + " bytes, but only " + std::to_string(r.remaining()) +
                                 " bytes remain");
            bool is_vertex, is_face, is_strip;
            const auto roles = ply_roles(e, is_vertex, is_face, is_strip);
            if (!is_vertex && !is_face && !is_strip && e.fixed_size()) {
                r.skip(item_min * static_cast<std::size_t>(e.count));
                continue;
            }
            ply_reserve(b, e.count, is_vertex, is_face);
            for (std::int64_t i = 0; i < e.count; ++i) {
                double xyz[3] = {0, 0, 0};
                const std::size_t item_start = r.offset();
                for (std::size_t k = 0; k < e.props.size(); ++k) {
                    const auto& p = e.props[k];
                    if (p.is_list()) {
                        if (r.remaining() < ply_size(p.count_type)) r.need(ply_size(p.count_type), "a list count", i);
                        const std::size_t at = r.offset();
                        std::int64_t n = 0;
                        (void)ply_get_int(r, p.count_type, n);
                        if (n < 0) fail_at_byte(name, at, "negative list count for '" + p.name + "'", i);
                        const std::size_t isz = ply_size(p.type);
                        if (static_cast<std::uint64_t>(n) > r.remaining() / isz)
                            fail_at_byte(name, at,
                                         "list '" + p.name + "' declares " + std::to_string(n) +
                                             " entries, more than the remaining " + std::to_string(r.remaining()) +
                                             " bytes can hold",
                                         i);
                        if (roles[k] != PlyRole::indices) {
                            r.skip(isz * static_cast<std::size_t>(n));
                            continue;
                        }
                        b.poly.clear();
                        for (std::int64_t j = 0; j < n; ++j) {
                            const std::size_t vat = r.offset();
                            std::int64_t v;
                            if (!ply_get_int(r, p.type, v)) fail_at_byte(name, vat, "vertex index is not an integer", i);
                            b.poly.push_back(check_index(v, is_strip, [&](const std::string& m) { fail_at_byte(name, vat, m, i); }));
                        }
                        ply_emit(b, is_strip, i, [&](const std::string& m) { fail_at_byte(name, item_start, m, i); });
                    } else {
                        if (r.remaining() < ply_size(p.type)) r.need(ply_size(p.type), "a vertex or face property", i);
                        if (roles[k] == PlyRole::skip) {
                            r.skip(ply_size(p.type));
                            continue;
                        }
                        const double d = ply_get_double(r, p.type);
                        xyz[static_cast<int>(roles[k]) - 1] = d;
                    }
                }
                if (is_vertex) {
                    if (!finite3(xyz[0], xyz[1], xyz[2]))
                        fail_at_byte(name, item_start, "vertex coordinate is not finite (NaN or Inf)", i);
                    b.m.points.emplace_back(xyz[0], xyz[1], xyz[2]);
                }
            }
        }
    }
    finish_surface(b.m, name);
    return std::move(b.m);
}

}  // namespace detail
HEXGEN_NAMESPACE_END
