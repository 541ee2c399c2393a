// hexgen/io/detail/mesh_output.hpp (private)
// Output plumbing shared by the mesh writers:
//   AtomicFile   writes a file whole or not at all: data goes to a temporary file in the target's folder
//                ("<dir>/.<name>.hexgen-tmp-<random>"), commit() renames it over the target; if commit() is
//                never reached (an exception, a failed write) the destructor removes the temporary, so an
//                existing target keeps its old content.
//   OutBuffer    a byte buffer with fast locale-free number formatting (std::to_chars: shortest text that
//                reads back to the same double) and raw / big-endian binary appends; it flushes to the
//                AtomicFile in large blocks.
#pragma once
#include <bit>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <vector>

#include "../../core/error.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail::mesh_io {

/// True when the host is little-endian (binary formats are written in host order where they allow it).
inline constexpr bool host_little_endian = std::endian::native == std::endian::little;

/// Byte-swaps a trivially copyable scalar.
template <class T>
inline T byteswap_value(T v) {
    static_assert(std::is_trivially_copyable_v<T>);
    unsigned char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
    std::memcpy(&v, b, sizeof(T));
    return v;
}

class AtomicFile {
public:
    explicit AtomicFile(const std::filesystem::path& target) : target_(target) {
        namespace fs = std::filesystem;
        fs::path dir = target.parent_path();
        if (dir.empty()) dir = ".";
        std::error_code ec;
        if (!fs::is_directory(dir, ec))
            throw Error("cannot write: folder " + dir.string() + " does not exist", {target.string()});
        if (fs::is_directory(target, ec)) throw Error("cannot write: the path is a folder", {target.string()});
        std::random_device rd;
        for (int attempt = 0; attempt < 16 && !file_; ++attempt) {
            const std::uint64_t r = (std::uint64_t(rd()) << 32) ^ rd() ^ reinterpret_cast<std::uintptr_t>(this);
            char suffix[32];
            std::snprintf(suffix, sizeof suffix, "%016llx", static_cast<unsigned long long>(r));
            temp_ = dir / ("." + target.filename().string() + ".hexgen-tmp-" + suffix);
            file_ = std::fopen(temp_.string().c_str(), "wbx");
        }
        if (!file_) throw Error("cannot create a temporary file in " + dir.string(), {target.string()});
    }
    AtomicFile(const AtomicFile&) = delete;
    AtomicFile& operator=(const AtomicFile&) = delete;
    ~AtomicFile() {
        if (file_) std::fclose(file_);
        if (!committed_) {
            std::error_code ec;
            std::filesystem::remove(temp_, ec);
        }
    }

    void write(const void* data, std::size_t n) {
        if (n && std::fwrite(data, 1, n, file_) != n)
            throw Error("write failed (disk full?)", {target_.string()});
        written_ += n;
    }
    std::uint64_t bytes_written() const { return written_; }

    /// Closes the temporary and renames it over the target.
    void commit() {
        const bool ok = std::fflush(file_) == 0;
        const bool closed = std::fclose(file_) == 0;
        file_ = nullptr;
        if (!ok || !closed) throw Error("write failed (disk full?)", {target_.string()});
        std::error_code ec;
        std::filesystem::rename(temp_, target_, ec);
        if (ec) throw Error("cannot rename the temporary file: " + ec.message(), {target_.string()});
        committed_ = true;
    }
    const std::filesystem::path& target() const { return target_; }

private:
    std::filesystem::path target_, temp_;
    std::FILE* file_ = nullptr;
    bool committed_ = false;
    std::uint64_t written_ = 0;
};

class OutBuffer {
public:
    static constexpr std::size_t flush_size = std::size_t(1) << 22;

    explicit OutBuffer(AtomicFile& f) : file_(f) { buf_.reserve(flush_size + 4096); }
    ~OutBuffer() = default;

    void flush() {
        file_.write(buf_.data(), buf_.size());
        buf_.clear();
    }
    void maybe_flush() {
        if (buf_.size() >= flush_size) flush();
    }
    /// Writes a big block directly (after what is buffered).
    void write_direct(const void* data, std::size_t n) {
        if (n < 65536) {
            bytes(data, n);
            return;
        }
        flush();
        file_.write(data, n);
    }

    OutBuffer& bytes(const void* data, std::size_t n) {
        const auto* c = static_cast<const char*>(data);
        buf_.insert(buf_.end(), c, c + n);
        maybe_flush();
        return *this;
    }
    OutBuffer& str(std::string_view s) { return bytes(s.data(), s.size()); }
    OutBuffer& operator<<(std::string_view s) { return str(s); }
    OutBuffer& operator<<(const char* s) { return str(s); }
    OutBuffer& operator<<(const std::string& s) { return str(s); }
    OutBuffer& operator<<(char c) {
        buf_.push_back(c);
        return *this;
    }
    template <class T, std::enable_if_t<std::is_arithmetic_v<T> && !std::is_same_v<T, char> && !std::is_same_v<T, bool>, int> = 0>
    OutBuffer& operator<<(T v) {
        return num(v);
    }
    /// Appends the text of a number (shortest round-trip form for floating point).
    template <class T>
    OutBuffer& num(T v) {
        char tmp[40];
        auto r = std::to_chars(tmp, tmp + sizeof tmp, v);
        buf_.insert(buf_.end(), tmp, r.ptr);
        return *this;
    }
    /// Appends the native bytes of a scalar.
    template <class T>
    OutBuffer& raw(T v) {
        return bytes(&v, sizeof v);
    }
    /// Appends a scalar in big-endian byte order.
    template <class T>
    OutBuffer& big_endian(T v) {
        if constexpr (std::endian::native == std::endian::little) v = byteswap_value(v);
        return bytes(&v, sizeof v);
    }
    std::vector<char>& data() { return buf_; }

private:
    AtomicFile& file_;
    std::vector<char> buf_;
};

/// Lower-case extension of a path including the dot (".vtu"), or "".
inline std::string lower_extension(const std::filesystem::path& p) {
    std::string e = p.extension().string();
    for (char& c : e)
        if (c >= 'A' && c <= 'Z') c = char(c - 'A' + 'a');
    return e;
}

}  // namespace detail::mesh_io
HEXGEN_NAMESPACE_END
