// hexgen/io/detail/mesh_inflate.hpp (private)
// zlib_inflate: decompresses one zlib stream (RFC 1950 wrapper around RFC 1951 DEFLATE: stored, fixed and
// dynamic Huffman blocks), as VTK's vtkZLibDataCompressor writes them. Used by the VTU reader for
// compressed files (ParaView's and meshio's default output), so no zlib library is needed.
//
// Input: the compressed bytes and the expected decompressed size (from the VTK block header). Output:
// the bytes appended to out. Returns false on any malformed stream (bad header, bad code, distance
// before the start, output longer than expected, input overrun); the Adler-32 trailer is checked.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "../../core/config.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail::mesh_io {

class Inflater {
public:
    Inflater(const unsigned char* in, std::size_t n) : in_(in), n_(n) {}

    bool run(std::vector<char>& out, std::size_t expected) {
        if (n_ < 6) return false;
        const unsigned cmf = in_[0], flg = in_[1];
        if ((cmf & 15) != 8 || ((cmf << 8) | flg) % 31 != 0 || (flg & 32)) return false;
        pos_ = 2;
        const std::size_t start = out.size();
        start_ = start;
        limit_ = start + expected;
        out.reserve(limit_);
        int last = 0;
        do {
            last = bits(1);
            const int type = bits(2);
            bool ok;
            if (type == 0)
                ok = stored(out);
            else if (type == 1)
                ok = fixed(out);
            else if (type == 2)
                ok = dynamic(out);
            else
                ok = false;
            if (!ok || bad_) return false;
        } while (!last);
        if (out.size() != limit_) return false;
        // Adler-32 of the output, big-endian after the byte-aligned end
        bitcnt_ = 0;
        if (pos_ + 4 > n_) return false;
        std::uint32_t a = 1, b = 0;
        for (std::size_t i = start; i < out.size(); ++i) {
            a = (a + static_cast<unsigned char>(out[i])) % 65521u;
            b = (b + a) % 65521u;
        }
        const std::uint32_t want = (std::uint32_t(in_[pos_]) << 24) | (std::uint32_t(in_[pos_ + 1]) << 16) | (std::uint32_t(in_[pos_ + 2]) << 8) | in_[pos_ + 3];
        return want == ((b << 16) | a);
    }

private:
    struct Huffman {
        std::uint16_t count[16] = {};
        std::uint16_t symbol[320] = {};
    };

    int bits(int k) {
        std::uint32_t v = bitbuf_;
        while (bitcnt_ < k) {
            if (pos_ >= n_) {
                bad_ = true;
                return 0;
            }
            v |= std::uint32_t(in_[pos_++]) << bitcnt_;
            bitcnt_ += 8;
        }
        bitbuf_ = v >> k;
        bitcnt_ -= k;
        return static_cast<int>(v & ((1u << k) - 1));
    }

    /// Canonical Huffman decode, one bit at a time (codes are stored most significant bit first).
    int decode(const Huffman& h) {
        int code = 0, first = 0, index = 0;
        for (int len = 1; len < 16; ++len) {
            code |= bits(1);
            if (bad_) return -1;
            const int count = h.count[len];
            if (code - first < count) return h.symbol[index + (code - first)];
            index += count;
            first += count;
            first <<= 1;
            code <<= 1;
        }
        return -1;
    }

    /// Builds a decoding table from code lengths; false if over-subscribed.
    static bool build(Huffman& h, const std::uint8_t* length, int n) {
        for (auto& c : h.count) c = 0;
        for (int s = 0; s < n; ++s) ++h.count[length[s]];
        if (h.count[0] == n) return true;  // no codes (allowed for an unused distance table)
        int left = 1;
        for (int len = 1; len < 16; ++len) {
            left <<= 1;
            left -= h.count[len];
            if (left < 0) return false;
        }
        std::uint16_t offs[16];
        offs[1] = 0;
        for (int len = 1; len < 15; ++len) offs[len + 1] = static_cast<std::uint16_t>(offs[len] + h.count[len]);
        for (int s = 0; s < n; ++s)
            if (length[s]) h.symbol[offs[length[s]]++] = static_cast<std::uint16_t>(s);
        return true;
    }

    bool stored(std::vector<char>& out) {
        bitbuf_ = 0;
        bitcnt_ = 0;
        if (pos_ + 4 > n_) return false;
        const unsigned len = in_[pos_] | (unsigned(in_[pos_ + 1]) << 8);
        const unsigned nlen = in_[pos_ + 2] | (unsigned(in_[pos_ + 3]) << 8);
        pos_ += 4;
        if (len != (~nlen & 0xffffu)) return false;
        if (pos_ + len > n_ || out.size() + len > limit_) return false;
        out.insert(out.end(), reinterpret_cast<const char*>(in_ + pos_), reinterpret_cast<const char*>(in_ + pos_ + len));
        pos_ += len;
        return true;
    }

    bool codes(std::vector<char>& out, const Huffman& lit, const Huffman& dist) {
        static constexpr std::uint16_t len_base[29] = {3, 4, 5, 6, 7, 8, 9, 10, 11, 13, 15, 17, 19, 23, 27, 31, 35, 43, 51, 59, 67, 83, 99, 115, 131, 163, 195, 227, 258};
        static constexpr std::uint8_t len_extra[29] = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};
        static constexpr std::uint16_t dist_base[30] = {1, 2, 3, 4, 5, 7, 9, 13, 17, 25, 33, 49, 65, 97, 129, 193, 257, 385, 513, 769, 1025, 1537, 2049, 3073, 4097, 6145, 8193, 12289, 16385, 24577};
        static constexpr std::uint8_t dist_extra[30] = {0, 0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6, 7, 7, 8, 8, 9, 9, 10, 10, 11, 11, 12, 12, 13, 13};
        for (;;) {
            const int sym = decode(lit);
            if (sym < 0 || bad_) return false;
            if (sym < 256) {
                if (out.size() >= limit_) return false;
                out.push_back(static_cast<char>(sym));
            } else if (sym == 256) {
                return true;
            } else {
                const int li = sym - 257;
                if (li >= 29) return false;
                const std::size_t len = len_base[li] + static_cast<std::size_t>(bits(len_extra[li]));
                const int ds = decode(dist);
                if (ds < 0 || ds >= 30 || bad_) return false;
                const std::size_t d = dist_base[ds] + static_cast<std::size_t>(bits(dist_extra[ds]));
                if (bad_ || d > out.size() - start_) return false;  // before this stream's first byte
                if (out.size() + len > limit_) return false;
                const std::size_t from = out.size() - d;
                for (std::size_t i = 0; i < len; ++i) out.push_back(out[from + i]);
            }
        }
    }

    bool fixed(std::vector<char>& out) {
        if (!fixed_built_) {
            std::uint8_t l[288];
            int s = 0;
            for (; s < 144; ++s) l[s] = 8;
            for (; s < 256; ++s) l[s] = 9;
            for (; s < 280; ++s) l[s] = 7;
            for (; s < 288; ++s) l[s] = 8;
            build(fixed_lit_, l, 288);
            std::uint8_t d[30];
            for (auto& x : d) x = 5;
            build(fixed_dist_, d, 30);
            fixed_built_ = true;
        }
        return codes(out, fixed_lit_, fixed_dist_);
    }

    bool dynamic(std::vector<char>& out) {
        static constexpr std::uint8_t order[19] = {16, 17, 18, 0, 8, 7, 9, 6, 10, 5, 11, 4, 12, 3, 13, 2, 14, 1, 15};
        const int nlen = bits(5) + 257, ndist = bits(5) + 1, ncode = bits(4) + 4;
        if (bad_ || nlen > 286 || ndist > 30) return false;
        std::uint8_t lengths[320] = {};
        for (int i = 0; i < ncode; ++i) lengths[order[i]] = static_cast<std::uint8_t>(bits(3));
        Huffman lencode, lit, dist;
        if (!build(lencode, lengths, 19)) return false;
        int i = 0;
        while (i < nlen + ndist) {
            int sym = decode(lencode);
            if (sym < 0 || bad_) return false;
            if (sym < 16) {
                lengths[i++] = static_cast<std::uint8_t>(sym);
            } else {
                std::uint8_t len = 0;
                int rep;
                if (sym == 16) {
                    if (i == 0) return false;
                    len = lengths[i - 1];
                    rep = 3 + bits(2);
                } else if (sym == 17) {
                    rep = 3 + bits(3);
                } else {
                    rep = 11 + bits(7);
                }
                if (i + rep > nlen + ndist) return false;
                while (rep--) lengths[i++] = len;
            }
        }
        if (lengths[256] == 0) return false;
        if (!build(lit, lengths, nlen) || !build(dist, lengths + nlen, ndist)) return false;
        return codes(out, lit, dist);
    }

    const unsigned char* in_;
    std::size_t n_, pos_ = 0, start_ = 0, limit_ = 0;
    std::uint32_t bitbuf_ = 0;
    int bitcnt_ = 0;
    bool bad_ = false;
    bool fixed_built_ = false;
    Huffman fixed_lit_, fixed_dist_;
};

/// Inflates one zlib stream of n bytes, appending exactly `expected` bytes to out; false when malformed.
inline bool zlib_inflate(const char* in, std::size_t n, std::size_t expected, std::vector<char>& out) {
    Inflater z(reinterpret_cast<const unsigned char*>(in), n);
    return z.run(out, expected);
}

}  // namespace detail::mesh_io
HEXGEN_NAMESPACE_END
