// hexgen/io/detail/mesh_vtk_common.hpp (private)
// Pieces shared by the VTU and legacy VTK readers:
//   VtkType + parse_vtk_type      scalar type names of both formats ("Float64", "double", "vtktypeint64", ...)
//   convert_values<T>             n binary values of a VtkType (optionally byte-swapped) converted to T
//   base64_decode                 tolerant decoder: skips white space, accepts '=' padding in the middle of
//                                 a stream (headers encoded separately from their data), stops after
//                                 `want` bytes
//   hex_from_vtk_cell             VTK_HEXAHEDRON (12) as is, VTK_VOXEL (11) reordered to hex corner order
//   vtk_cell_type_name            readable names for skipped cell types
//   HexCollector                  gathers hex cells, per-hex integer cell data and skipped-cell counts
#pragma once
#include <array>
#include <cstdint>
#include <cstring>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "../../core/hex_mesh.hpp"
#include "mesh_input.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail::mesh_io {

enum class VtkType { i8, u8, i16, u16, i32, u32, i64, u64, f32, f64, invalid };

inline std::size_t vtk_type_size(VtkType t) {
    switch (t) {
        case VtkType::i8: case VtkType::u8: return 1;
        case VtkType::i16: case VtkType::u16: return 2;
        case VtkType::i32: case VtkType::u32: case VtkType::f32: return 4;
        case VtkType::i64: case VtkType::u64: case VtkType::f64: return 8;
        default: return 0;
    }
}
inline bool vtk_type_is_integer(VtkType t) { return t != VtkType::f32 && t != VtkType::f64 && t != VtkType::invalid; }

inline VtkType parse_vtk_type(std::string_view s) {
    const std::string l = to_lower(s);
    if (l == "int8" || l == "char" || l == "signed_char" || l == "vtktypeint8") return VtkType::i8;
    if (l == "uint8" || l == "unsigned_char" || l == "bit" || l == "vtktypeuint8") return VtkType::u8;
    if (l == "int16" || l == "short" || l == "vtktypeint16") return VtkType::i16;
    if (l == "uint16" || l == "unsigned_short" || l == "vtktypeuint16") return VtkType::u16;
    if (l == "int32" || l == "int" || l == "vtktypeint32") return VtkType::i32;
    if (l == "uint32" || l == "unsigned_int" || l == "vtktypeuint32") return VtkType::u32;
    if (l == "int64" || l == "long" || l == "vtktypeint64" || l == "vtkidtype" || l == "long_long") return VtkType::i64;
    if (l == "uint64" || l == "unsigned_long" || l == "vtktypeuint64" || l == "unsigned_long_long") return VtkType::u64;
    if (l == "float32" || l == "float" || l == "vtktypefloat32") return VtkType::f32;
    if (l == "float64" || l == "double" || l == "vtktypefloat64") return VtkType::f64;
    return VtkType::invalid;
}

template <class S>
inline S load_scalar(const char* p, bool swap) {
    S v;
    std::memcpy(&v, p, sizeof(S));
    return swap ? byteswap_value(v) : v;
}

/// Converts n values of type t at src (byte-swapped when swap) into dst.
template <class T>
inline void convert_values(const char* src, std::size_t n, VtkType t, bool swap, T* dst) {
    auto run = [&](auto tag) {
        using S = decltype(tag);
        if constexpr (std::is_same_v<S, T>) {
            if (!swap) {
                std::memcpy(dst, src, n * sizeof(S));
                return;
            }
        }
        for (std::size_t i = 0; i < n; ++i) dst[i] = static_cast<T>(load_scalar<S>(src + i * sizeof(S), swap));
    };
    switch (t) {
        case VtkType::i8: run(std::int8_t{}); break;
        case VtkType::u8: run(std::uint8_t{}); break;
        case VtkType::i16: run(std::int16_t{}); break;
        case VtkType::u16: run(std::uint16_t{}); break;
        case VtkType::i32: run(std::int32_t{}); break;
        case VtkType::u32: run(std::uint32_t{}); break;
        case VtkType::i64: run(std::int64_t{}); break;
        case VtkType::u64: run(std::uint64_t{}); break;
        case VtkType::f32: run(float{}); break;
        case VtkType::f64: run(double{}); break;
        default: break;
    }
}

inline int base64_value(char c) {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
}

/// Decodes base64 from p (advancing it) until out holds `want` bytes or the text ends (a character that is
/// neither base64, '=' nor white space). Returns false on a malformed group.
inline bool base64_decode(const char*& p, const char* end, std::size_t want, std::vector<char>& out) {
    int q[4];
    while (out.size() < want) {
        int k = 0, pad = 0;
        while (k < 4 && p < end) {
            const char c = *p;
            if (is_space(c)) {
                ++p;
                continue;
            }
            if (c == '=') {
                q[k++] = 0;
                ++pad;
                ++p;
                continue;
            }
            const int v = base64_value(c);
            if (v < 0 || pad) break;
            q[k++] = v;
            ++p;
        }
        if (k == 0) return true;
        if (k < 4) return false;
        const std::uint32_t bits = (std::uint32_t(q[0]) << 18) | (std::uint32_t(q[1]) << 12) | (std::uint32_t(q[2]) << 6) | std::uint32_t(q[3]);
        const char b[3] = {char(bits >> 16), char(bits >> 8), char(bits)};
        const int nb = 3 - pad;
        if (nb <= 0) return false;
        out.insert(out.end(), b, b + nb);
    }
    return true;
}

inline const char* vtk_cell_type_name(std::int64_t t) {
    switch (t) {
        case 1: return "vertex";
        case 2: return "poly_vertex";
        case 3: return "line";
        case 4: return "poly_line";
        case 5: return "triangle";
        case 6: return "triangle_strip";
        case 7: return "polygon";
        case 8: return "pixel";
        case 9: return "quad";
        case 10: return "tetra";
        case 13: return "wedge";
        case 14: return "pyramid";
        case 21: return "quadratic_edge";
        case 22: return "quadratic_triangle";
        case 23: return "quadratic_quad";
        case 24: return "quadratic_tetra";
        case 25: return "quadratic_hexahedron";
        case 29: return "triquadratic_hexahedron";
        case 42: return "polyhedron";
        default: return "other";
    }
}

/// Collects the hexes of a VTK cell list (connectivity + offsets + types) and their integer cell data.
struct HexCollector {
    std::vector<std::size_t> kept;  ///< cell index (in the file's cell list) of each kept hex
    std::map<std::string, std::int64_t> skipped;

    /// cell c with corners ids[0..n): appends a hex to mesh when it is one, else counts it.
    template <class Id>
    void add(HexMesh& mesh, std::size_t c, std::int64_t type, const Id* ids, std::int64_t n, std::int64_t num_points,
             const MeshCursor& cur, bool binary) {
        if ((type == 12 || type == 11) && n == 8) {
            Hex h;
            static constexpr int voxel[8] = {0, 1, 3, 2, 4, 5, 7, 6};
            for (int k = 0; k < 8; ++k) {
                const std::int64_t v = static_cast<std::int64_t>(ids[type == 11 ? voxel[k] : k]);
                if (v < 0 || v >= num_points) {
                    const std::string msg = "cell " + std::to_string(c) + " corner index " + std::to_string(v) + " is out of range [0, " +
                                            std::to_string(num_points) + ")";
                    binary ? cur.fail_binary(msg) : cur.fail(msg);
                }
                h[k] = static_cast<Index>(v);
            }
            mesh.hexes.push_back(h);
            kept.push_back(c);
        } else {
            ++skipped[vtk_cell_type_name(type)];
        }
    }
    /// Keeps the values of the kept cells of a per-cell integer array; false when a value exceeds Int32.
    bool take_attribute(HexMesh& mesh, const std::string& name, const std::vector<std::int64_t>& values) const {
        std::vector<std::int32_t> a(kept.size());
        for (std::size_t i = 0; i < kept.size(); ++i) {
            const std::int64_t v = values[kept[i]];
            if (v < INT32_MIN || v > INT32_MAX) return false;
            a[i] = static_cast<std::int32_t>(v);
        }
        mesh.cell_attributes[name] = std::move(a);
        return true;
    }
};

}  // namespace detail::mesh_io
HEXGEN_NAMESPACE_END
