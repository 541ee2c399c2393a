// hexgen/io/detail/surface_stl.hpp
// STL surface reader, ASCII or binary, with exact welding of corner coordinates.
//
// Binary vs ASCII is decided by size: a file of exactly 84 + 50 n bytes (n = the uint32 facet count at
// byte 80) is binary, whatever its first word. Otherwise a file starting with "solid" (and holding no
// NUL byte in its first 512 bytes) is ASCII; anything else is a binary STL whose facet count does not fit
// the file, reported with the byte offset of the count (no allocation is attempted). Binary files with
// extra bytes after the last facet are accepted (trailing bytes ignored) when they are not ASCII-like.
// Corners with bit-identical coordinates (after mapping -0 to +0) become one point, in order of first
// appearance. NaN/Inf coordinates are an Error with the byte offset (binary) or line (ASCII) and facet.
#pragma once
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "surface_common.hpp"
#include "text_scanner.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail {

/// Maps exact coordinates to point indices (open addressing on the coordinate bits).
class PointWelder {
public:
    PointWelder(SurfaceMesh& m, std::size_t expected_points) : m_(m) {
        std::size_t cap = 16;
        while (cap < 2 * expected_points) cap <<= 1;
        slots_.assign(cap, invalid_index);
    }
    Index insert(double x, double y, double z) {
        if (x == 0.0) x = 0.0;  // -0 -> +0
        if (y == 0.0) y = 0.0;
        if (z == 0.0) z = 0.0;
        if (2 * (m_.points.size() + 1) > slots_.size()) grow();
        const std::size_t mask = slots_.size() - 1;
        std::size_t h = hash(x, y, z) & mask;
        while (true) {
            const Index id = slots_[h];
            if (id == invalid_index) {
                const Index nid = static_cast<Index>(m_.points.size());
                m_.points.emplace_back(x, y, z);
                slots_[h] = nid;
                return nid;
            }
            const Point& p = m_.points[static_cast<std::size_t>(id)];
            if (p.x() == x && p.y() == y && p.z() == z) return id;
            h = (h + 1) & mask;
        }
    }

private:
    static std::uint64_t bits(double d) {
        std::uint64_t u;
        std::memcpy(&u, &d, 8);
        return u;
    }
    static std::size_t hash(double x, double y, double z) {
        std::uint64_t h = bits(x) * 0x9E3779B97F4A7C15ull;
        h ^= (bits(y) + 0x632BE59BD9B4E019ull) * 0xC2B2AE3D27D4EB4Full;
        h ^= (bits(z) + 0x165667B19E3779F9ull) * 0x27D4EB2F165667C5ull;
        h ^= h >> 29;
        return static_cast<std::size_t>(h);
    }
    void grow() {
        std::vector<Index> old(slots_.size() * 2, invalid_index);
        old.swap(slots_);
        const std::size_t mask = slots_.size() - 1;
        for (std::size_t i = 0; i < m_.points.size(); ++i) {
            const Point& p = m_.points[i];
            std::size_t h = hash(p.x(), p.y(), p.z()) & mask;
            while (slots_[h] != invalid_index) h = (h + 1) & mask;
            slots_[h] = static_cast<Index>(i);
        }
    }
    SurfaceMesh& m_;
    std::vector<Index> slots_;
};

inline bool stl_looks_ascii(std::string_view bytes) {
    std::size_t i = 0;
    while (i < bytes.size() && TextScanner::is_space(bytes[i])) ++i;
    if (bytes.size() - i < 5 || ascii_lower(bytes.substr(i, 5)) != "solid") return false;
    const std::size_t n = bytes.size() < 512 ? bytes.size() : 512;
    return std::memchr(bytes.data(), '\0', n) == nullptr;
}

inline SurfaceMesh parse_stl_binary(std::string_view bytes, std::string_view name, std::uint32_t n) {
    SurfaceMesh m;
    m.triangles.reserve(n);
    m.source_polygon.reserve(n);
    m.points.reserve(n / 2 + 3);
    PointWelder weld(m, n / 2 + 3);
    const unsigned char* base = reinterpret_cast<const unsigned char*>(bytes.data());
    auto get_float = [&](std::size_t off) {
        std::uint32_t u = std::uint32_t(base[off]) | (std::uint32_t(base[off + 1]) << 8) |
                          (std::uint32_t(base[off + 2]) << 16) | (std::uint32_t(base[off + 3]) << 24);
        float f;
        std::memcpy(&f, &u, 4);
        return static_cast<double>(f);
    };
    for (std::uint32_t f = 0; f < n; ++f) {
        const std::size_t off = 84 + std::size_t(f) * 50;
        Tri t;
        for (int k = 0; k < 3; ++k) {
            const std::size_t vo = off + 12 + std::size_t(k) * 12;
            const double x = get_float(vo), y = get_float(vo + 4), z = get_float(vo + 8);
            if (!finite3(x, y, z)) fail_at_byte(name, vo, "vertex coordinate is not finite (NaN or Inf)", f);
            t[k] = weld.insert(x, y, z);
        }
        m.triangles.push_back(t);
        m.source_polygon.push_back(static_cast<Index>(f));
    }
    return m;
}

inline SurfaceMesh parse_stl_ascii(std::string_view bytes, std::string_view name) {
    SurfaceMesh m;
    PointWelder weld(m, bytes.size() / 250 + 16);
    TextScanner s(bytes, name);
    std::vector<Index> corners;
    bool in_facet = false, in_solid = false;
    Index facet = 0;
    std::string low;
    auto is = [&low](std::string_view, const char* word) { return low == word; };
    while (true) {
        std::string_view tok = s.next_token();
        if (tok.empty()) break;
        low = ascii_lower(tok.substr(0, 16));
        if (is(tok, "solid")) {
            if (in_solid) s.fail("'solid' inside a solid");
            in_solid = true;
            s.next_line();  // the name, if any
        } else if (is(tok, "endsolid")) {
            if (in_facet) s.fail("'endsolid' inside a facet", facet);
            in_solid = false;
            s.next_line();
        } else if (is(tok, "facet")) {
            if (!in_solid) s.fail("'facet' outside 'solid'", facet);
            if (in_facet) s.fail("'facet' inside a facet (missing 'endfacet')", facet);
            in_facet = true;
            corners.clear();
            std::string_view n = s.token();
            if (!n.empty()) {
                if (ascii_lower(n) != "normal") s.fail("expected 'normal' after 'facet'", facet);
                for (int k = 0; k < 3; ++k) (void)s.read_double("facet normal");
            }
        } else if (is(tok, "outer")) {
            if (!in_facet) s.fail("'outer loop' outside a facet", facet);
            if (ascii_lower(s.token().substr(0, 16)) != "loop") s.fail("expected 'loop' after 'outer'", facet);
        } else if (is(tok, "vertex")) {
            if (!in_facet) s.fail("'vertex' outside a facet", facet);
            const double x = s.read_double("vertex x"), y = s.read_double("vertex y"), z = s.read_double("vertex z");
            if (!finite3(x, y, z)) s.fail("vertex coordinate is not finite (NaN or Inf)", facet);
            if (corners.size() > 1000000) s.fail("facet with too many vertices", facet);
            corners.push_back(weld.insert(x, y, z));
        } else if (is(tok, "endloop")) {
            if (!in_facet) s.fail("'endloop' outside a facet", facet);
        } else if (is(tok, "endfacet")) {
            if (!in_facet) s.fail("'endfacet' without 'facet'", facet);
            if (corners.size() < 3)
                s.fail("facet with " + std::to_string(corners.size()) + " vertices (3 needed)", facet);
            add_fan(m, corners.data(), corners.size(), facet);
            ++facet;
            in_facet = false;
        } else {
            s.fail("unexpected word in ASCII STL" + std::string(" '") + std::string(tok.substr(0, 24)) + "'", facet);
        }
    }
    if (in_facet) s.fail("unexpected end of file inside a facet", facet);
    return m;
}

inline SurfaceMesh parse_stl(std::string_view bytes, std::string_view name) {
    if (bytes.empty()) fail_file(name, "empty file");
    SurfaceMesh m;
    if (bytes.size() >= 84) {
        const unsigned char* b = reinterpret_cast<const unsigned char*>(bytes.data());
        const std::uint32_t n = std::uint32_t(b[80]) | (std::uint32_t(b[81]) << 8) | (std::uint32_t(b[82]) << 16) |
                                (std::uint32_t(b[83]) << 24);
        const std::uint64_t need = 84 + 50 * std::uint64_t(n);
        if (need == bytes.size()) {
            m = parse_stl_binary(bytes, name, n);
        } else if (stl_looks_ascii(bytes)) {
            m = parse_stl_ascii(bytes, name);
        } else if (need < bytes.size()) {
            m = parse_stl_binary(bytes, name, n);
        } else {
            fail_at_byte(name, 80,
                         "binary STL header declares " + std::to_string(n) + " facets (" + std::to_string(need) +
                             " bytes) but the file has only " + std::to_string(bytes.size()) +
                             " bytes (truncated or not an STL file)");
        }
    } else if (stl_looks_ascii(bytes)) {
        m = parse_stl_ascii(bytes, name);
    } else {
        fail_at_byte(name, 0, "file of " + std::to_string(bytes.size()) +
                                  " bytes is neither ASCII STL nor a binary STL (84-byte header needed)");
    }
    finish_surface(m, name);
    return m;
}

}  // namespace detail
HEXGEN_NAMESPACE_END
