// hexgen/tree/detail/morton.hpp
// Morton (Z-order) codes of 21-bit integer coordinates (63-bit codes), and an open-addressing hash set of
// tree nodes keyed by (root, level-marked Morton code). Private to the tree.
#pragma once
#include <cstdint>
#include <vector>

#include "../../core/config.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail {

inline std::uint64_t morton_split3(std::uint64_t x) {
    x &= 0x1fffffULL;
    x = (x | x << 32) & 0x1f00000000ffffULL;
    x = (x | x << 16) & 0x1f0000ff0000ffULL;
    x = (x | x << 8) & 0x100f00f00f00f00fULL;
    x = (x | x << 4) & 0x10c30c30c30c30c3ULL;
    x = (x | x << 2) & 0x1249249249249249ULL;
    return x;
}
inline std::uint64_t morton_compact3(std::uint64_t x) {
    x &= 0x1249249249249249ULL;
    x = (x ^ (x >> 2)) & 0x10c30c30c30c30c3ULL;
    x = (x ^ (x >> 4)) & 0x100f00f00f00f00fULL;
    x = (x ^ (x >> 8)) & 0x1f0000ff0000ffULL;
    x = (x ^ (x >> 16)) & 0x1f00000000ffffULL;
    x = (x ^ (x >> 32)) & 0x1fffffULL;
    return x;
}
inline std::uint64_t morton_encode(std::uint64_t x, std::uint64_t y, std::uint64_t z) {
    return morton_split3(x) | (morton_split3(y) << 1) | (morton_split3(z) << 2);
}
inline void morton_decode(std::uint64_t m, std::int64_t& x, std::int64_t& y, std::int64_t& z) {
    x = static_cast<std::int64_t>(morton_compact3(m));
    y = static_cast<std::int64_t>(morton_compact3(m >> 1));
    z = static_cast<std::int64_t>(morton_compact3(m >> 2));
}

inline std::uint64_t hash_mix(std::uint64_t h) {
    h ^= h >> 33;
    h *= 0xff51afd7ed558ccdULL;
    h ^= h >> 33;
    h *= 0xc4ceb9fe1a85ec53ULL;
    h ^= h >> 33;
    return h;
}

/// Open-addressing set of tree nodes keyed by (root, level-marked code) with a leaf / internal state.
/// When root and code fit in 63 bits (code_bits + bits(roots) <= 63) entries are one packed 64-bit word
/// (bit 63 = internal), otherwise 16-byte entries; the capacity is not a power of two (fast range reduction)
/// so the table stays near its 0.7 load target: memory traffic, not hashing, is what costs here.
class NodeSet {
public:
    enum : std::uint8_t { empty = 0, leaf = 1, internal = 2 };
    NodeSet(std::size_t expected, int code_bits, std::size_t num_roots) : code_bits_(code_bits) {
        int root_bits = 0;
        while ((std::size_t{1} << root_bits) < num_roots) ++root_bits;
        narrow_ = code_bits + root_bits <= 63;
        allocate(expected * 10 / 7 + 16);
    }

    std::uint8_t state(std::int32_t root, std::uint64_t code) const {
        if (narrow_) {
            const std::uint64_t key = pack(root, code);
            std::size_t i = slot(key);
            while (true) {
                const std::uint64_t e = narrow_table_[i];
                if (e == 0) return empty;
                if ((e & key_mask) == key) return (e >> 63) ? internal : leaf;
                i = next(i);
            }
        }
        std::size_t i = slot(wide_hash(root, code));
        while (true) {
            const Entry& e = wide_table_[i];
            if (e.state == empty) return empty;
            if (e.code == code && e.root == root) return e.state;
            i = next(i);
        }
    }
    /// Inserts or updates; returns true if the node was new.
    bool set(std::int32_t root, std::uint64_t code, std::uint8_t st) {
        if ((size_ + 1) * 10 > capacity_ * 7) grow();
        if (narrow_) {
            const std::uint64_t key = pack(root, code);
            const std::uint64_t val = key | (st == internal ? (std::uint64_t{1} << 63) : 0);
            std::size_t i = slot(key);
            while (true) {
                std::uint64_t& e = narrow_table_[i];
                if (e == 0) {
                    e = val;
                    ++size_;
                    return true;
                }
                if ((e & key_mask) == key) {
                    e = val;
                    return false;
                }
                i = next(i);
            }
        }
        std::size_t i = slot(wide_hash(root, code));
        while (true) {
            Entry& e = wide_table_[i];
            if (e.state == empty) {
                e = Entry{code, root, st};
                ++size_;
                return true;
            }
            if (e.code == code && e.root == root) {
                e.state = st;
                return false;
            }
            i = next(i);
        }
    }
    std::size_t size() const { return size_; }
    /// Hints the cache that (root, code) will be looked up soon.
    void prefetch(std::int32_t root, std::uint64_t code) const {
#if defined(__GNUC__) || defined(__clang__)
        if (narrow_) __builtin_prefetch(&narrow_table_[slot(pack(root, code))]);
        else __builtin_prefetch(&wide_table_[slot(wide_hash(root, code))]);
#else
        (void)root;
        (void)code;
#endif
    }

private:
    static constexpr std::uint64_t key_mask = ~(std::uint64_t{1} << 63);
    struct Entry {
        std::uint64_t code = 0;
        std::int32_t root = 0;
        std::uint8_t state = empty;
    };
    std::uint64_t pack(std::int32_t root, std::uint64_t code) const {
        return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(root)) << code_bits_) | code;
    }
    static std::uint64_t wide_hash(std::int32_t root, std::uint64_t code) {
        return code ^ (static_cast<std::uint64_t>(static_cast<std::uint32_t>(root)) * 0x9e3779b97f4a7c15ULL);
    }
    std::size_t slot(std::uint64_t key) const {
        const std::uint64_t h = hash_mix(key);
        return static_cast<std::size_t>((static_cast<unsigned __int128>(h) * capacity_) >> 64);
    }
    std::size_t next(std::size_t i) const { return i + 1 == capacity_ ? 0 : i + 1; }
    void allocate(std::size_t cap) {
        capacity_ = cap;
        size_ = 0;
        if (narrow_) narrow_table_.assign(cap, 0);
        else wide_table_.assign(cap, Entry{});
    }
    void grow() {
        std::vector<std::uint64_t> on;
        std::vector<Entry> ow;
        on.swap(narrow_table_);
        ow.swap(wide_table_);
        allocate(capacity_ * 2);
        for (std::uint64_t e : on)
            if (e != 0) {
                const std::uint64_t key = e & key_mask;
                std::size_t i = slot(key);
                while (narrow_table_[i] != 0) i = next(i);
                narrow_table_[i] = e;
                ++size_;
            }
        for (const Entry& e : ow)
            if (e.state != empty) set(e.root, e.code, e.state);
    }
    std::vector<std::uint64_t> narrow_table_;
    std::vector<Entry> wide_table_;
    std::size_t capacity_ = 0;
    std::size_t size_ = 0;
    int code_bits_ = 0;
    bool narrow_ = true;
};

/// Hash map from exact integer 3D keys to a dense index (vertex welding by key).
class KeyIndex {
public:
    explicit KeyIndex(std::size_t expected = 16) {
        std::size_t cap = 16;
        while (cap < expected * 2) cap <<= 1;
        keys_.resize(cap);
        vals_.assign(cap, -1);
        mask_ = cap - 1;
    }
    /// Index of key; if absent, assigns next_index and returns it (inserted = true).
    std::int32_t find_or_insert(const std::array<std::int64_t, 3>& k, std::int32_t next_index, bool& inserted) {
        if ((size_ + 1) * 10 > keys_.size() * 7) grow();
        std::size_t i = slot(k);
        while (true) {
            if (vals_[i] < 0) {
                keys_[i] = k;
                vals_[i] = next_index;
                ++size_;
                inserted = true;
                return next_index;
            }
            if (keys_[i][0] == k[0] && keys_[i][1] == k[1] && keys_[i][2] == k[2]) {
                inserted = false;
                return vals_[i];
            }
            i = (i + 1) & mask_;
        }
    }

    /// Index of key, -1 if absent.
    std::int32_t find(const std::array<std::int64_t, 3>& k) const {
        std::size_t i = slot(k);
        while (true) {
            if (vals_[i] < 0) return -1;
            if (keys_[i][0] == k[0] && keys_[i][1] == k[1] && keys_[i][2] == k[2]) return vals_[i];
            i = (i + 1) & mask_;
        }
    }
    std::size_t size() const { return size_; }

private:
    std::size_t slot(const std::array<std::int64_t, 3>& k) const {
        std::uint64_t h = hash_mix(static_cast<std::uint64_t>(k[0]) * 0x9e3779b97f4a7c15ULL ^
                                   static_cast<std::uint64_t>(k[1]) * 0xc2b2ae3d27d4eb4fULL ^
                                   static_cast<std::uint64_t>(k[2]) * 0x165667b19e3779f9ULL);
        return h & mask_;
    }
    void grow() {
        std::vector<std::array<std::int64_t, 3>> ok;
        std::vector<std::int32_t> ov;
        ok.swap(keys_);
        ov.swap(vals_);
        keys_.resize(ok.size() * 2);
        vals_.assign(ok.size() * 2, -1);
        mask_ = keys_.size() - 1;
        size_ = 0;
        for (std::size_t j = 0; j < ok.size(); ++j)
            if (ov[j] >= 0) {
                bool ins;
                find_or_insert(ok[j], ov[j], ins);
            }
    }
    std::vector<std::array<std::int64_t, 3>> keys_;
    std::vector<std::int32_t> vals_;
    std::size_t mask_ = 0;
    std::size_t size_ = 0;
};

}  // namespace detail
HEXGEN_NAMESPACE_END
