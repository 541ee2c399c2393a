// hexgen/io/detail/surface_common.hpp
// Pieces shared by the surface readers: loading a whole file into memory, throwing located errors,
// a little-endian / big-endian byte cursor for binary formats, the finite-coordinate check, the
// polygon fan split and the final "has triangles" check.
//
// Inputs are raw bytes and a file name for messages; outputs are SurfaceMesh pieces or hexgen::Error.
#pragma once
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <string_view>

#include "../../core/error.hpp"
#include "../../core/surface_mesh.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail {

/// Reads a whole file as bytes. Throws Error naming the file when it cannot be opened or read.
inline std::string read_file_bytes(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error("cannot open file for reading", ErrorLocation{path.string(), -1, -1, -1});
    in.seekg(0, std::ios::end);
    const std::streamoff size = in.tellg();
    if (size < 0) throw Error("cannot determine the file size", ErrorLocation{path.string(), -1, -1, -1});
    in.seekg(0, std::ios::beg);
    std::string bytes(static_cast<std::size_t>(size), '\0');
    if (size > 0 && !in.read(bytes.data(), size))
        throw Error("read failed", ErrorLocation{path.string(), -1, -1, -1});
    return bytes;
}

/// Throws Error at a byte offset of a binary file.
[[noreturn]] inline void fail_at_byte(std::string_view file, std::size_t offset, const std::string& message,
                                      std::int64_t element = -1) {
    ErrorLocation w;
    w.file = std::string(file);
    w.byte_offset = static_cast<std::int64_t>(offset);
    w.element = element;
    throw Error(message, std::move(w));
}
/// Throws Error for the whole file (no line or byte).
[[noreturn]] inline void fail_file(std::string_view file, const std::string& message) {
    ErrorLocation w;
    w.file = std::string(file);
    throw Error(message, std::move(w));
}
/// Throws Error at a text line.
[[noreturn]] inline void fail_at_line(std::string_view file, std::int64_t line, const std::string& message,
                                      std::int64_t element = -1) {
    ErrorLocation w;
    w.file = std::string(file);
    w.line = line;
    w.element = element;
    throw Error(message, std::move(w));
}

inline bool finite3(double x, double y, double z) { return std::isfinite(x) && std::isfinite(y) && std::isfinite(z); }

/// Cursor over binary data with explicit byte order; all reads are bounds-checked by the caller
/// through need() so a truncated file is an Error, never an out-of-bounds read.
class ByteReader {
public:
    ByteReader(std::string_view bytes, std::string_view file, bool big_endian, std::size_t start = 0)
        : data_(bytes), file_(file), big_(big_endian), pos_(start) {}

    std::size_t offset() const { return pos_; }
    std::size_t remaining() const { return pos_ <= data_.size() ? data_.size() - pos_ : 0; }
    void seek(std::size_t off) { pos_ = off; }
    void skip(std::size_t n) { pos_ += n; }
    /// Fails with "truncated" when fewer than n bytes remain.
    void need(std::size_t n, const char* what, std::int64_t element = -1) const {
        if (remaining() < n)
            fail_at_byte(file_, pos_, std::string("unexpected end of data while reading ") + what + " (" +
                                          std::to_string(n) + " bytes needed, " + std::to_string(remaining()) + " left)",
                         element);
    }
    template <class T>
    T get() {  // caller has checked need(sizeof(T))
        T v;
        unsigned char b[sizeof(T)];
        std::memcpy(b, data_.data() + pos_, sizeof(T));
        if (big_ != (std::endian::native == std::endian::big)) {
            for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
        }
        std::memcpy(&v, b, sizeof(T));
        pos_ += sizeof(T);
        return v;
    }

private:
    std::string_view data_;
    std::string_view file_;
    bool big_;
    std::size_t pos_;
};

/// Appends the fan triangles (v0, vi, vi+1) of a polygon to the mesh, all tagged with polygon id.
inline void add_fan(SurfaceMesh& m, const Index* v, std::size_t n, Index polygon) {
    for (std::size_t i = 1; i + 1 < n; ++i) {
        m.triangles.push_back(Tri{v[0], v[i], v[i + 1]});
        m.source_polygon.push_back(polygon);
    }
}

/// The final checks every reader applies: at least one triangle.
inline void finish_surface(const SurfaceMesh& m, std::string_view file) {
    if (m.triangles.empty()) fail_file(file, "the file holds no triangles");
}

/// ASCII lower-case copy (format names, extensions).
inline std::string ascii_lower(std::string_view s) {
    std::string r(s);
    for (char& c : r)
        if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
    return r;
}

inline constexpr std::int64_t max_index_count = std::numeric_limits<Index>::max();

}  // namespace detail
HEXGEN_NAMESPACE_END
