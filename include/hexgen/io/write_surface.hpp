// hexgen/io/write_surface.hpp
// Writing a SurfaceMesh as OBJ, OFF, binary STL or binary little-endian PLY, chosen by the extension
// (.obj .off .stl .ply, any case), plus write_surface_to_memory for the same bytes in a string.
//
// OBJ/OFF numbers are the shortest text that reads back to the same double (std::to_chars); PLY stores
// doubles and int32 indices (exact round trip); STL stores float32 corners (the STL format limit) and a
// facet normal. The file is written to a temporary file in the same folder and then renamed over the
// target, so the target holds either the whole new file or its previous content. Throws hexgen::Error
// naming the file on I/O failure, an unknown extension or a triangle index out of range.
#pragma once
#include <charconv>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <system_error>

#include "../core/error.hpp"
#include "../core/surface_mesh.hpp"
#include "detail/surface_common.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail {

inline void append_double(std::string& out, double v) {
    char buf[32];
    auto r = std::to_chars(buf, buf + sizeof buf, v);
    out.append(buf, r.ptr);
}
inline void append_int(std::string& out, std::int64_t v) {
    char buf[24];
    auto r = std::to_chars(buf, buf + sizeof buf, v);
    out.append(buf, r.ptr);
}
template <class T>
void append_le(std::string& out, T v) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if constexpr (std::endian::native == std::endian::big)
        for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
    out.append(reinterpret_cast<const char*>(b), sizeof(T));
}

inline void check_surface_indices(const SurfaceMesh& m, std::string_view name) {
    const Index n = m.num_points();
    for (std::size_t t = 0; t < m.triangles.size(); ++t)
        for (Index v : m.triangles[t])
            if (v < 0 || v >= n) {
                ErrorLocation w;
                w.file = std::string(name);
                w.element = static_cast<std::int64_t>(t);
                throw Error("triangle index " + std::to_string(v) + " out of range (" + std::to_string(n) +
                                " points); nothing written",
                            std::move(w));
            }
}

// "x y z\n" of one point, shared by the OBJ and OFF writers.
inline void append_point_line(std::string& o, const Point& p) {
    append_double(o, p.x());
    o += ' ';
    append_double(o, p.y());
    o += ' ';
    append_double(o, p.z());
    o += '\n';
}

// "a b c\n" of one triangle's vertex indices plus `base` (1 for OBJ, 0 for OFF).
inline void append_triangle_line(std::string& o, const Tri& t, std::int64_t base) {
    append_int(o, t[0] + base);
    o += ' ';
    append_int(o, t[1] + base);
    o += ' ';
    append_int(o, t[2] + base);
    o += '\n';
}

inline std::string surface_to_obj(const SurfaceMesh& m) {
    std::string o;
    o.reserve(m.points.size() * 60 + m.triangles.size() * 24 + 64);
    o += "# written by hexgen " HEXGEN_VERSION_STRING "\n";
    for (const Point& p : m.points) {
        o += "v ";
        append_point_line(o, p);
    }
    for (const Tri& t : m.triangles) {
        o += "f ";
        append_triangle_line(o, t, 1);
    }
    return o;
}

inline std::string surface_to_off(const SurfaceMesh& m) {
    std::string o;
    o.reserve(m.points.size() * 60 + m.triangles.size() * 24 + 64);
    o += "OFF\n# written by hexgen " HEXGEN_VERSION_STRING "\n";
    append_int(o, m.num_points());
    o += ' ';
    append_int(o, m.num_triangles());
    o += " 0\n";
    for (const Point& p : m.points) {
        append_point_line(o, p);
    }
    for (const Tri& t : m.triangles) {
        o += "3 ";
        append_triangle_line(o, t, 0);
    }
    return o;
}

inline std::string surface_to_stl(const SurfaceMesh& m) {
    std::string o;
    o.reserve(84 + 50 * m.triangles.size());
    std::string header = "binary STL written by hexgen " HEXGEN_VERSION_STRING;
    header.resize(80, ' ');
    o += header;
    append_le<std::uint32_t>(o, static_cast<std::uint32_t>(m.triangles.size()));
    for (const Tri& t : m.triangles) {
        const Point& a = m.points[t[0]];
        const Point& b = m.points[t[1]];
        const Point& c = m.points[t[2]];
        Vec3 n = (b - a).cross(c - a);
        const double len = n.norm();
        if (len > 0) n /= len;
        for (int k = 0; k < 3; ++k) append_le<float>(o, static_cast<float>(n[k]));
        for (const Point* p : {&a, &b, &c})
            for (int k = 0; k < 3; ++k) append_le<float>(o, static_cast<float>((*p)[k]));
        append_le<std::uint16_t>(o, 0);
    }
    return o;
}

inline std::string surface_to_ply(const SurfaceMesh& m) {
    std::string o;
    o.reserve(256 + 24 * m.points.size() + 13 * m.triangles.size());
    o += "ply\nformat binary_little_endian 1.0\ncomment written by hexgen " HEXGEN_VERSION_STRING "\n";
    o += "element vertex ";
    append_int(o, m.num_points());
    o += "\nproperty double x\nproperty double y\nproperty double z\nelement face ";
    append_int(o, m.num_triangles());
    o += "\nproperty list uchar int vertex_indices\nend_header\n";
    for (const Point& p : m.points)
        for (int k = 0; k < 3; ++k) append_le<double>(o, p[k]);
    for (const Tri& t : m.triangles) {
        append_le<std::uint8_t>(o, 3);
        for (int k = 0; k < 3; ++k) append_le<std::int32_t>(o, t[k]);
    }
    return o;
}

/// Writes bytes to path through a temporary file in the same folder and a rename.
inline void write_file_atomically(const std::filesystem::path& path, std::string_view bytes) {
    namespace fs = std::filesystem;
    fs::path tmp = path;
    tmp += ".hexgen-tmp";
    {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        if (!out) throw Error("cannot open a temporary file for writing next to the target", ErrorLocation{path.string(), -1, -1, -1});
        out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
        out.flush();
        if (!out) {
            out.close();
            std::error_code ec;
            fs::remove(tmp, ec);
            throw Error("write failed (disk full?)", ErrorLocation{path.string(), -1, -1, -1});
        }
    }
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) {
        std::error_code ec2;
        fs::remove(tmp, ec2);
        throw Error("cannot rename the temporary file onto the target: " + ec.message(),
                    ErrorLocation{path.string(), -1, -1, -1});
    }
}

}  // namespace detail

/// The bytes write_surface would write for a format "obj", "off", "stl" (binary) or "ply" (binary LE).
inline std::string write_surface_to_memory(const SurfaceMesh& m, std::string_view format,
                                           std::string_view name = "<memory>") {
    std::string f = detail::ascii_lower(format);
    if (!f.empty() && f[0] == '.') f.erase(0, 1);
    if (f != "obj" && f != "off" && f != "stl" && f != "ply")
        detail::fail_file(name, "unknown surface format '" + std::string(format.substr(0, 32)) +
                                    "' (supported: obj, off, stl, ply)");
    detail::check_surface_indices(m, name);
    if (f == "obj") return detail::surface_to_obj(m);
    if (f == "off") return detail::surface_to_off(m);
    if (f == "stl") return detail::surface_to_stl(m);
    return detail::surface_to_ply(m);
}

/// Writes a surface; the format comes from the extension (.obj .off .stl .ply, case-insensitive).
inline void write_surface(const SurfaceMesh& m, const std::filesystem::path& path) {
    const std::string ext = detail::ascii_lower(path.extension().string());
    if (ext != ".obj" && ext != ".off" && ext != ".stl" && ext != ".ply")
        detail::fail_file(path.string(), "unknown surface file extension '" + path.extension().string() +
                                             "' (supported: .obj .off .stl .ply)");
    const std::string bytes = write_surface_to_memory(m, ext, path.string());
    detail::write_file_atomically(path, bytes);
}

HEXGEN_NAMESPACE_END
