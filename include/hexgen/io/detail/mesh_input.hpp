// hexgen/io/detail/mesh_input.hpp (private)
// Input plumbing for the mesh readers: the whole file in memory and a cursor over it.
//
//   read_file_bytes(path)   the file's bytes (throws hexgen::Error when it cannot be opened)
//   MeshCursor              position in those bytes with locale-free number parsing (std::from_chars),
//                           tokens, lines, native / byte-swapped binary scalars, count checks against the
//                           bytes left (check_count: before any allocation sized by the file), and errors
//                           that name the file and the 1-based line (text) or the byte offset (binary).
#pragma once
#include <algorithm>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "../../core/error.hpp"
#include "mesh_output.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail::mesh_io {

/// What a reader found besides the mesh (copied into the public ReadMeshInfo).
struct ReadStats {
    std::string format;                          ///< "vtu", "vtk", "msh41", "msh22", "medit", "inp"
    bool binary = false;                         ///< binary data in the file
    std::map<std::string, std::int64_t> skipped; ///< non-hex cells skipped, by type name
};

inline std::vector<char> read_file_bytes(const std::filesystem::path& path) {
    std::FILE* f = std::fopen(path.string().c_str(), "rb");
    if (!f) throw Error("cannot open the file", {path.string()});
    std::vector<char> data;
    std::error_code ec;
    const auto size = std::filesystem::file_size(path, ec);
    if (!ec && size > 0) {  // one read of the announced size, then whatever follows (a growing file)
        data.resize(static_cast<std::size_t>(size));
        data.resize(std::fread(data.data(), 1, data.size(), f));
    }
    char chunk[1 << 16];
    std::size_t n;
    while ((n = std::fread(chunk, 1, sizeof chunk, f)) > 0) data.insert(data.end(), chunk, chunk + n);
    const bool bad = std::ferror(f) != 0;
    std::fclose(f);
    if (bad) throw Error("read error", {path.string()});
    return data;
}

inline bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }

inline bool iequals(std::string_view a, std::string_view b) {
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i) {
        char x = a[i], y = b[i];
        if (x >= 'A' && x <= 'Z') x = char(x - 'A' + 'a');
        if (y >= 'A' && y <= 'Z') y = char(y - 'A' + 'a');
        if (x != y) return false;
    }
    return true;
}
inline std::string to_lower(std::string_view s) {
    std::string r(s);
    for (char& c : r)
        if (c >= 'A' && c <= 'Z') c = char(c - 'A' + 'a');
    return r;
}

class MeshCursor {
public:
    MeshCursor(const char* begin, const char* end, std::string file) : begin_(begin), p_(begin), end_(end), file_(std::move(file)) {}

    const char* pos() const { return p_; }
    void seek(const char* p) { p_ = p; }
    const char* begin() const { return begin_; }
    const char* end() const { return end_; }
    std::size_t left() const { return static_cast<std::size_t>(end_ - p_); }
    bool at_end() const { return p_ >= end_; }
    const std::string& file() const { return file_; }

    /// Error at a text position (reports the line).
    [[noreturn]] void fail(const std::string& msg, const char* at = nullptr) const {
        const char* q = at ? at : p_;
        q = std::min(std::max(q, begin_), end_);
        const std::int64_t line = 1 + std::count(begin_, q, '\n');
        throw Error(msg, {file_, line, -1, -1});
    }
    /// Error at a binary position (reports the byte offset).
    [[noreturn]] void fail_binary(const std::string& msg, const char* at = nullptr) const {
        const char* q = at ? at : p_;
        throw Error(msg, {file_, -1, static_cast<std::int64_t>(q - begin_), -1});
    }

    void skip_space() {
        while (p_ < end_ && is_space(*p_)) ++p_;
    }
    /// Skips blanks and tabs only (not line ends).
    void skip_blanks() {
        while (p_ < end_ && (*p_ == ' ' || *p_ == '\t' || *p_ == '\r')) ++p_;
    }
    /// Next white-space separated token (empty at the end).
    std::string_view token() {
        skip_space();
        const char* s = p_;
        while (p_ < end_ && !is_space(*p_)) ++p_;
        return {s, static_cast<std::size_t>(p_ - s)};
    }
    std::string_view peek_token() {
        const char* save = p_;
        auto t = token();
        p_ = save;
        return t;
    }
    /// Rest of the current line without the line end; moves past it.
    std::string_view line() {
        const char* s = p_;
        const char* e = static_cast<const char*>(std::memchr(p_, '\n', static_cast<std::size_t>(end_ - p_)));
        if (!e) e = end_;
        p_ = e < end_ ? e + 1 : end_;
        const char* t = e;
        while (t > s && (t[-1] == '\r' || t[-1] == ' ' || t[-1] == '\t')) --t;
        return {s, static_cast<std::size_t>(t - s)};
    }
    /// Moves past the end of the current line.
    void skip_line() { (void)line(); }

    template <class T = std::int64_t>
    T integer(const char* what = "an integer") {
        skip_space();
        const char* s = p_;
        if (p_ < end_ && *p_ == '+') ++p_;
        T v{};
        auto r = std::from_chars(p_, end_, v);
        if (r.ec != std::errc() || (r.ptr < end_ && !is_space(*r.ptr) && *r.ptr != ',')) fail(std::string("expected ") + what, s);
        p_ = r.ptr;
        return v;
    }
    double real(const char* what = "a number") {
        skip_space();
        const char* s = p_;
        if (p_ < end_ && *p_ == '+') ++p_;
        double v = 0;
        auto r = std::from_chars(p_, end_, v);
        if (r.ec != std::errc()) {
            // Fortran exponents (1.0D+00) from some Abaqus / MEDIT writers
            std::string tmp;
            const char* q = p_;
            while (q < end_ && !is_space(*q) && *q != ',' && tmp.size() < 64) tmp += (*q == 'D' || *q == 'd') ? 'e' : *q, ++q;
            auto r2 = std::from_chars(tmp.data(), tmp.data() + tmp.size(), v);
            if (r2.ec != std::errc() || r2.ptr != tmp.data() + tmp.size()) fail(std::string("expected ") + what, s);
            p_ = q;
            return v;
        }
        if (r.ptr < end_ && !is_space(*r.ptr) && *r.ptr != ',') fail(std::string("expected ") + what, s);
        p_ = r.ptr;
        return v;
    }
    /// Expects a literal keyword token (case-sensitive).
    void expect(std::string_view word) {
        const char* s = (skip_space(), p_);
        if (token() != word) fail("expected \"" + std::string(word) + "\"", s);
    }

    /// Throws unless count items of at least min_bytes each fit in the bytes left. Call before allocating.
    void check_count(std::int64_t count, std::size_t min_bytes, const char* what, bool binary = false) const {
        if (count < 0) binary ? fail_binary(std::string("negative ") + what + " count") : fail(std::string("negative ") + what + " count");
        if (min_bytes && static_cast<std::uint64_t>(count) > left() / min_bytes) {
            const std::string msg = std::string(what) + " count " + std::to_string(count) + " does not fit in the file (" +
                                    std::to_string(left()) + " bytes left)";
            binary ? fail_binary(msg) : fail(msg);
        }
    }

    /// A binary scalar in native order (swap = true: the other byte order).
    template <class T>
    T binary(bool swap = false) {
        if (left() < sizeof(T)) fail_binary("unexpected end of binary data");
        T v;
        std::memcpy(&v, p_, sizeof(T));
        p_ += sizeof(T);
        return swap ? byteswap_value(v) : v;
    }
    void skip_bytes(std::size_t n) {
        if (left() < n) fail_binary("unexpected end of binary data");
        p_ += n;
    }

private:
    const char* begin_;
    const char* p_;
    const char* end_;
    std::string file_;
};

}  // namespace detail::mesh_io
HEXGEN_NAMESPACE_END
