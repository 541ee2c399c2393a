// hexgen/io/detail/mesh_vtu_reader.hpp (private)
// VTK XML UnstructuredGrid (.vtu) reader.
//
// Input: the file's bytes. Handles header_type UInt32 / UInt64, byte_order Little / BigEndian, DataArray
// format "ascii", "binary" (inline base64) and "appended" (AppendedData encoding "raw" or "base64"), every
// integer / float scalar type, several Pieces (concatenated), zlib-compressed data (vtkZLibDataCompressor,
// decoded by mesh_inflate.hpp); other compressors (LZ4, LZMA) are refused with an Error. Output: a
// HexMesh with the hex cells (VTK_HEXAHEDRON, and VTK_VOXEL reordered), other cells counted by type in
// ReadStats::skipped, and every single-component integer CellData array as a cell attribute (float
// arrays, e.g. the scaled Jacobian, are dropped).
#pragma once
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "mesh_inflate.hpp"
#include "mesh_input.hpp"
#include "mesh_vtk_common.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail::mesh_io {

struct XmlTag {
    std::string_view name;
    std::vector<std::pair<std::string_view, std::string_view>> attrs;
    bool closing = false, self_closing = false;
    const char* start = nullptr;  ///< '<'
    const char* after = nullptr;  ///< just past '>'
    std::string_view attr(std::string_view key) const {
        for (const auto& [k, v] : attrs)
            if (k == key) return v;
        return {};
    }
    bool has(std::string_view key) const {
        for (const auto& kv : attrs)
            if (kv.first == key) return true;
        return false;
    }
};

/// Parses the next tag at or after cur.pos() (skipping text, comments, <?...?> and <!...>); false at end.
inline bool next_xml_tag(MeshCursor& cur, const char* limit, XmlTag& tag) {
    static constexpr std::string_view comment_end = "-->";
    const char* p = cur.pos();
    for (;;) {
        p = static_cast<const char*>(std::memchr(p, '<', static_cast<std::size_t>(limit - p)));
        if (!p) return false;
        if (p + 1 < limit && (p[1] == '?' || p[1] == '!')) {
            const char* close = (p + 3 < limit && p[1] == '!' && p[2] == '-' && p[3] == '-')
                                    ? std::search(p, limit, comment_end.begin(), comment_end.end())
                                    : static_cast<const char*>(std::memchr(p, '>', static_cast<std::size_t>(limit - p)));
            if (!close || close >= limit) cur.fail("unterminated XML markup", p);
            p = close + 1;
            continue;
        }
        break;
    }
    tag = XmlTag{};
    tag.start = p;
    ++p;
    if (p < limit && *p == '/') tag.closing = true, ++p;
    const char* n = p;
    while (p < limit && !is_space(*p) && *p != '>' && *p != '/') ++p;
    tag.name = {n, static_cast<std::size_t>(p - n)};
    for (;;) {
        while (p < limit && is_space(*p)) ++p;
        if (p >= limit) cur.fail("unterminated XML tag", tag.start);
        if (*p == '>') {
            ++p;
            break;
        }
        if (*p == '/' && p + 1 < limit && p[1] == '>') {
            tag.self_closing = true;
            p += 2;
            break;
        }
        const char* k = p;
        while (p < limit && *p != '=' && !is_space(*p) && *p != '>') ++p;
        std::string_view key{k, static_cast<std::size_t>(p - k)};
        while (p < limit && is_space(*p)) ++p;
        if (p >= limit || *p != '=') cur.fail("malformed XML attribute", k);
        ++p;
        while (p < limit && is_space(*p)) ++p;
        if (p >= limit || (*p != '"' && *p != '\'')) cur.fail("malformed XML attribute value", k);
        const char q = *p++;
        const char* v = p;
        while (p < limit && *p != q) ++p;
        if (p >= limit) cur.fail("unterminated XML attribute value", k);
        tag.attrs.emplace_back(key, std::string_view{v, static_cast<std::size_t>(p - v)});
        ++p;
    }
    tag.after = p;
    cur.seek(p);
    return true;
}

struct VtuArray {
    std::string name;
    VtkType type = VtkType::invalid;
    int components = 1;
    std::string format;            ///< ascii / binary / appended
    std::uint64_t offset = 0;      ///< appended offset
    const char* text = nullptr;    ///< inline content
    const char* text_end = nullptr;
    const char* tag = nullptr;     ///< for error positions
};

struct VtuPiece {
    std::int64_t points = 0, cells = 0;
    VtuArray coords, connectivity, offsets, types;
    bool has_coords = false, has_conn = false, has_offsets = false, has_types = false;
    std::vector<VtuArray> cell_data;
};

struct VtuContext {
    MeshCursor* cur;
    bool swap = false;
    std::size_t header_size = 4;
    const char* appended = nullptr;  ///< first byte after '_'
    const char* appended_end = nullptr;
    bool appended_base64 = false;
    bool zlib = false;  ///< vtkZLibDataCompressor blocks
};

/// Decodes array a (expected count values) into out, converting to T.
template <class T>
inline void vtu_decode(const VtuContext& ctx, const VtuArray& a, std::uint64_t count, std::vector<T>& out) {
    MeshCursor& cur = *ctx.cur;
    const std::size_t ts = vtk_type_size(a.type);
    if (ts == 0) cur.fail("DataArray \"" + a.name + "\": unsupported type", a.tag);
    out.clear();
    if (a.format == "ascii") {
        // at least 2 bytes per value ("0 ")
        if (count > static_cast<std::uint64_t>(a.text_end - a.text) / 2 + 1)
            cur.fail("DataArray \"" + a.name + "\" holds fewer values than " + std::to_string(count), a.tag);
        out.resize(count);
        MeshCursor sub(cur.begin(), a.text_end, cur.file());
        sub.seek(a.text);
        for (std::uint64_t i = 0; i < count; ++i) {
            if (vtk_type_is_integer(a.type))
                out[i] = static_cast<T>(sub.integer<std::int64_t>("an integer in a DataArray"));
            else
                out[i] = static_cast<T>(sub.real("a number in a DataArray"));
        }
        return;
    }
    const std::uint64_t nbytes_expected = count * ts;
    const std::string& nm = a.name;
    // Where the bytes come from: raw appended data (pointer) or base64 text decoded on demand.
    const bool base64 = a.format == "binary" || (a.format == "appended" && ctx.appended_base64);
    if (a.format != "binary" && a.format != "appended") cur.fail("DataArray \"" + nm + "\": unknown format \"" + a.format + "\"", a.tag);
    if (a.format == "appended" && !ctx.appended) cur.fail("DataArray \"" + nm + "\" is appended but the file has no AppendedData", a.tag);
    const char* p;
    const char* end;
    if (a.format == "binary") {
        p = a.text, end = a.text_end;
    } else {
        if (a.offset > static_cast<std::uint64_t>(ctx.appended_end - ctx.appended)) cur.fail("DataArray \"" + nm + "\": offset past the appended data", a.tag);
        p = ctx.appended + a.offset, end = ctx.appended_end;
    }
    const char* raw_start = p;
    std::vector<char> decoded;
    auto ensure = [&](std::uint64_t n) -> const char* {  // first n bytes of the array's block
        if (base64) {
            if (n > static_cast<std::uint64_t>(end - raw_start)) cur.fail("DataArray \"" + nm + "\" runs past the end of its data", a.tag);
            if (!base64_decode(p, end, static_cast<std::size_t>(n), decoded) || decoded.size() < n)
                cur.fail("DataArray \"" + nm + "\": bad or short base64 data", a.tag);
            return decoded.data();
        }
        if (n > static_cast<std::uint64_t>(end - raw_start)) cur.fail_binary("DataArray \"" + nm + "\" runs past the end of the file", raw_start);
        return raw_start;
    };
    const std::size_t hs = ctx.header_size;
    auto header = [&](const char* h, std::size_t i) -> std::uint64_t {
        return hs == 8 ? load_scalar<std::uint64_t>(h + 8 * i, ctx.swap) : load_scalar<std::uint32_t>(h + 4 * i, ctx.swap);
    };
    if (!ctx.zlib) {
        const std::uint64_t nbytes = header(ensure(hs), 0);
        if (nbytes != nbytes_expected)
            cur.fail("DataArray \"" + nm + "\" holds " + std::to_string(nbytes) + " bytes, expected " + std::to_string(nbytes_expected), a.tag);
        const char* d = ensure(hs + nbytes);
        out.resize(count);
        convert_values(d + hs, count, a.type, ctx.swap, out.data());
        return;
    }
    // zlib: [nblocks][block size][last block size][compressed size of each block] then the blocks
    const std::uint64_t nblocks = header(ensure(3 * hs), 0);
    if (nblocks > static_cast<std::uint64_t>(end - raw_start) / hs) cur.fail("DataArray \"" + nm + "\": implausible compressed block count", a.tag);
    const char* h = ensure((3 + nblocks) * hs);
    const std::uint64_t bs = header(h, 1), last = header(h, 2);
    std::uint64_t total = 0, csum = 0;
    for (std::uint64_t b = 0; b < nblocks; ++b) {
        total += (b + 1 == nblocks && last) ? last : bs;
        csum += header(h, static_cast<std::size_t>(3 + b));
    }
    if (total != nbytes_expected)
        cur.fail("DataArray \"" + nm + "\" holds " + std::to_string(total) + " bytes, expected " + std::to_string(nbytes_expected), a.tag);
    if (total > 1100 * (csum + 16))  // deflate cannot expand more than ~1032:1
        cur.fail("DataArray \"" + nm + "\": compressed sizes too small for " + std::to_string(total) + " bytes", a.tag);
    const std::uint64_t hdr = (3 + nblocks) * hs;
    const char* d = ensure(hdr + csum);
    std::vector<char> plain;
    plain.reserve(static_cast<std::size_t>(total));
    std::uint64_t at = hdr;
    for (std::uint64_t b = 0; b < nblocks; ++b) {
        const std::uint64_t c = header(d, static_cast<std::size_t>(3 + b));
        const std::uint64_t u = (b + 1 == nblocks && last) ? last : bs;
        if (!zlib_inflate(d + at, static_cast<std::size_t>(c), static_cast<std::size_t>(u), plain))
            cur.fail("DataArray \"" + nm + "\": corrupt zlib block " + std::to_string(b), a.tag);
        at += c;
    }
    out.resize(count);
    convert_values(plain.data(), count, a.type, ctx.swap, out.data());
}

inline std::int64_t xml_int(MeshCursor& cur, const XmlTag& tag, std::string_view key) {
    const std::string_view v = tag.attr(key);
    std::int64_t x = 0;
    auto r = std::from_chars(v.data(), v.data() + v.size(), x);
    if (v.empty() || r.ec != std::errc() || x < 0) cur.fail("missing or bad " + std::string(key) + " attribute", tag.start);
    return x;
}

inline HexMesh read_vtu(const std::vector<char>& bytes, const std::string& file, ReadStats& stats) {
    const char* begin = bytes.data();
    const char* end = begin + bytes.size();
    MeshCursor cur(begin, end, file);
    stats.format = "vtu";
    VtuContext ctx{&cur};

    // The XML part ends where the appended data starts.
    const char* limit = end;
    {
        static const std::string_view key = "<AppendedData";
        const char* a = std::search(begin, end, key.begin(), key.end());
        if (a != end) limit = a;
    }

    XmlTag tag;
    std::vector<VtuPiece> pieces;
    std::vector<std::string_view> stack;
    bool seen_file = false;
    while (next_xml_tag(cur, limit, tag)) {
        if (tag.closing) {
            if (!stack.empty()) stack.pop_back();
            continue;
        }
        if (tag.name == "VTKFile") {
            seen_file = true;
            if (tag.attr("type") != "UnstructuredGrid")
                cur.fail("VTKFile type \"" + std::string(tag.attr("type")) + "\" is not UnstructuredGrid", tag.start);
            const std::string_view comp = tag.attr("compressor");
            if (comp == "vtkZLibDataCompressor")
                ctx.zlib = true;
            else if (!comp.empty())
                cur.fail("compressed VTU files (" + std::string(comp) + ") are not supported; only vtkZLibDataCompressor is", tag.start);
            const std::string_view bo = tag.attr("byte_order");
            ctx.swap = (bo == "BigEndian") == host_little_endian && !bo.empty();
            const std::string_view ht = tag.attr("header_type");
            if (ht == "UInt64")
                ctx.header_size = 8;
            else if (ht.empty() || ht == "UInt32")
                ctx.header_size = 4;
            else
                cur.fail("unsupported header_type \"" + std::string(ht) + "\"", tag.start);
        } else if (tag.name == "Piece") {
            if (!seen_file) cur.fail("Piece outside VTKFile", tag.start);
            VtuPiece pc;
            pc.points = xml_int(cur, tag, "NumberOfPoints");
            pc.cells = xml_int(cur, tag, "NumberOfCells");
            pieces.push_back(std::move(pc));
        } else if (tag.name == "DataArray") {
            if (pieces.empty()) cur.fail("DataArray outside a Piece", tag.start);
            VtuArray a;
            a.tag = tag.start;
            a.name = std::string(tag.attr("Name"));
            a.type = parse_vtk_type(tag.attr("type"));
            if (tag.has("NumberOfComponents")) a.components = static_cast<int>(xml_int(cur, tag, "NumberOfComponents"));
            a.format = std::string(tag.attr("format"));
            if (a.format.empty()) a.format = "ascii";
            if (a.format == "appended") a.offset = static_cast<std::uint64_t>(xml_int(cur, tag, "offset"));
            if (!tag.self_closing) {
                a.text = tag.after;
                static const std::string_view close = "</DataArray";
                const char* c = std::search(tag.after, limit, close.begin(), close.end());
                if (c == limit) cur.fail("DataArray without </DataArray>", tag.start);
                a.text_end = c;
                cur.seek(c);
            }
            const std::string_view parent = stack.empty() ? std::string_view{} : stack.back();
            VtuPiece& pc = pieces.back();
            if (parent == "Points") {
                pc.coords = a, pc.has_coords = true;
            } else if (parent == "Cells") {
                if (a.name == "connectivity") pc.connectivity = a, pc.has_conn = true;
                if (a.name == "offsets") pc.offsets = a, pc.has_offsets = true;
                if (a.name == "types") pc.types = a, pc.has_types = true;
            } else if (parent == "CellData") {
                pc.cell_data.push_back(a);
            }
            if (!tag.self_closing) stack.push_back(tag.name);
            continue;
        }
        if (!tag.self_closing) stack.push_back(tag.name);
    }
    if (!seen_file) cur.fail("not a VTK XML file (no <VTKFile>)", begin);

    if (limit != end) {
        cur.seek(limit);
        if (!next_xml_tag(cur, end, tag) || tag.name != "AppendedData") cur.fail("malformed AppendedData", limit);
        const std::string_view enc = tag.attr("encoding");
        ctx.appended_base64 = enc == "base64";
        if (!ctx.appended_base64 && enc != "raw") cur.fail("unknown AppendedData encoding \"" + std::string(enc) + "\"", limit);
        const char* u = static_cast<const char*>(std::memchr(tag.after, '_', static_cast<std::size_t>(end - tag.after)));
        if (!u) cur.fail("AppendedData without '_' marker", limit);
        ctx.appended = u + 1;
        ctx.appended_end = end;
    }

    HexMesh mesh;
    HexCollector collect;
    std::size_t cell_base = 0;
    std::map<std::string, std::vector<std::int64_t>> attrs;  // per file cell
    std::map<std::string, bool> attr_ok;
    std::vector<double> coords;
    std::vector<std::int64_t> conn, offs, types, values;
    cur.seek(begin);  // counts are checked against the whole file
    for (const VtuPiece& pc : pieces) {
        const std::int64_t base = mesh.num_points();
        if (!ctx.zlib) {  // compressed data may hold more values than the file has bytes
            cur.check_count(pc.points, 1, "point");
            cur.check_count(pc.cells, 1, "cell");
        }
        if (pc.points > 0) {
            if (!pc.has_coords) cur.fail("Piece without Points");
            if (pc.coords.components != 3) cur.fail("Points must have 3 components", pc.coords.tag);
            vtu_decode(ctx, pc.coords, static_cast<std::uint64_t>(pc.points) * 3, coords);
            const std::size_t old = mesh.points.size();
            mesh.points.resize(old + static_cast<std::size_t>(pc.points));
            std::memcpy(static_cast<void*>(mesh.points.data() + old), coords.data(), coords.size() * sizeof(double));
        }
        if (pc.cells > 0) {
            if (!pc.has_conn || !pc.has_offsets || !pc.has_types) cur.fail("Cells needs connectivity, offsets and types");
            vtu_decode(ctx, pc.offsets, static_cast<std::uint64_t>(pc.cells), offs);
            vtu_decode(ctx, pc.types, static_cast<std::uint64_t>(pc.cells), types);
            const std::int64_t total = offs.back();
            if (total < 0) cur.fail("negative cell offsets", pc.offsets.tag);
            if (!ctx.zlib) cur.check_count(total, pc.connectivity.format == "ascii" ? 2 : 1, "connectivity value");
            vtu_decode(ctx, pc.connectivity, static_cast<std::uint64_t>(total), conn);
            std::int64_t prev = 0;
            const std::int64_t num_points = mesh.num_points();
            mesh.hexes.reserve(mesh.hexes.size() + static_cast<std::size_t>(pc.cells));
            collect.kept.reserve(collect.kept.size() + static_cast<std::size_t>(pc.cells));
            for (std::int64_t c = 0; c < pc.cells; ++c) {
                const std::int64_t o = offs[c];
                if (o < prev || o > total) cur.fail("cell offsets are not increasing within the connectivity", pc.offsets.tag);
                if (types[c] == 12 && o - prev == 8) {  // fast path
                    Hex h;
                    for (int k = 0; k < 8; ++k) {
                        const std::int64_t v = conn[prev + k] + base;
                        if (v < base || v >= num_points)
                            cur.fail("cell " + std::to_string(c) + " corner index " + std::to_string(conn[prev + k]) + " is out of range", pc.connectivity.tag);
                        h[k] = static_cast<Index>(v);
                    }
                    mesh.hexes.push_back(h);
                    collect.kept.push_back(cell_base + static_cast<std::size_t>(c));
                } else {
                    std::int64_t ids[8];
                    const std::int64_t n = o - prev;
                    if ((types[c] == 11 || types[c] == 12) && n == 8)
                        for (int k = 0; k < 8; ++k) ids[k] = conn[prev + k] + base;
                    collect.add(mesh, cell_base + static_cast<std::size_t>(c), types[c], ids, n, num_points, cur, false);
                }
                prev = o;
            }
        }
        // integer cell data (kept only when every piece has it)
        for (const VtuArray& a : pc.cell_data) {
            if (a.components != 1 || !vtk_type_is_integer(a.type) || a.name.empty()) continue;
            vtu_decode(ctx, a, static_cast<std::uint64_t>(pc.cells), values);
            auto& dst = attrs[a.name];
            if (dst.size() != cell_base) attr_ok[a.name] = false;
            dst.resize(cell_base);
            dst.insert(dst.end(), values.begin(), values.end());
            attr_ok.try_emplace(a.name, true);
        }
        cell_base += static_cast<std::size_t>(pc.cells);
    }
    for (auto& [name, v] : attrs)
        if (attr_ok[name] && v.size() == cell_base) collect.take_attribute(mesh, name, v);
    stats.skipped = collect.skipped;
    stats.binary = ctx.appended != nullptr;
    for (const VtuPiece& pc : pieces) stats.binary = stats.binary || pc.coords.format == "binary";
    return mesh;
}

}  // namespace detail::mesh_io
HEXGEN_NAMESPACE_END
