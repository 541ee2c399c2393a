// hexgen/conform/detail/key_map.hpp  (private)
// FlatKeyMap: an open-addressing hash map from a small trivially-copyable key (exact integer grid keys,
// id pairs) to a 32-bit value, for the conform stage's hot loops (no node allocation, linear probing,
// power-of-two capacity, no erase). Inputs: Key with operator== and a hash functor, and the value that marks an
// empty slot (never stored; default invalid_index); output: find / insert / assign.
#pragma once
#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <vector>

#include "../../core/config.hpp"
#include "../../core/detail/u64_key_map.hpp"
#include "../../core/error.hpp"
#include "../../core/types.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail {

/// Hash of any key made of 64-bit words (GridKey, arrays of ids widened to 64 bit).
template <class Key>
struct WordHash {
    std::uint64_t operator()(const Key& k) const {
        static_assert(sizeof(Key) % 8 == 0, "key must be made of 64-bit words");
        std::uint64_t h = 0x9e3779b97f4a7c15ULL;
        const unsigned char* p = reinterpret_cast<const unsigned char*>(&k);
        for (std::size_t i = 0; i < sizeof(Key); i += 8) {
            std::uint64_t w;
            std::memcpy(&w, p + i, 8);
            h = (h ^ w) * 0x9fb21c651e98df25ULL;
            h ^= h >> 29;
        }
        return u64_mix(h);
    }
};

/// Key equality of the hot loops: operator== of the key, and component-wise for exact grid keys (std::array's
/// operator== goes through an out-of-line memcmp call, 7% of the conform stage's time).
template <class Key>
inline bool key_equal(const Key& a, const Key& b) { return a == b; }
inline bool key_equal(const std::array<std::int64_t, 3>& a, const std::array<std::int64_t, 3>& b) {
    return a[0] == b[0] && a[1] == b[1] && a[2] == b[2];
}

template <class Key, class Hash = WordHash<Key>, Index Empty = invalid_index>
class FlatKeyMap {
public:
    explicit FlatKeyMap(std::size_t expected = 16) { rehash(expected * 2 + 16); }

    /// Value stored for k, or Empty.
    Index find(const Key& k) const {
        std::size_t i = Hash{}(k) & mask_;
        while (true) {
            const Index v = vals_[i];
            if (v == Empty) return Empty;
            if (key_equal(keys_[i], k)) return v;
            i = (i + 1) & mask_;
        }
    }
    /// Inserts (k, v) if k is absent; returns the stored value (the old one if k was present).
    Index insert(const Key& k, Index v) {
        if ((size_ + 1) * 2 > vals_.size()) rehash(vals_.size() * 2);
        std::size_t i = Hash{}(k) & mask_;
        while (true) {
            if (vals_[i] == Empty) {
                keys_[i] = k;
                vals_[i] = v;
                ++size_;
                return v;
            }
            if (key_equal(keys_[i], k)) return vals_[i];
            i = (i + 1) & mask_;
        }
    }
    /// Stores v for k (inserting or overwriting); returns the previous value (Empty if k was absent).
    Index assign(const Key& k, Index v) {
        if ((size_ + 1) * 2 > vals_.size()) rehash(vals_.size() * 2);
        std::size_t i = Hash{}(k) & mask_;
        while (true) {
            if (vals_[i] == Empty) {
                keys_[i] = k;
                vals_[i] = v;
                ++size_;
                return Empty;
            }
            if (key_equal(keys_[i], k)) {
                const Index old = vals_[i];
                vals_[i] = v;
                return old;
            }
            i = (i + 1) & mask_;
        }
    }
    std::size_t size() const { return size_; }

private:
    void rehash(std::size_t want) {
        std::size_t cap = 16;
        while (cap < want) cap <<= 1;
        std::vector<Key> ok = std::move(keys_);
        std::vector<Index> ov = std::move(vals_);
        keys_.assign(cap, Key{});
        vals_.assign(cap, Empty);
        mask_ = cap - 1;
        size_ = 0;
        for (std::size_t i = 0; i < ov.size(); ++i)
            if (ov[i] != Empty) insert(ok[i], ov[i]);
    }
    std::vector<Key> keys_;
    std::vector<Index> vals_;
    std::size_t mask_ = 0;
    std::size_t size_ = 0;
};


/// GridCellMap: exact map from (grid key, level) to a 32-bit value for keys inside a known key box [lo, hi].
/// When the box and the levels fit in 63 bits (per axis bit_width(hi - lo), 5 bits of level), the key is packed
/// into one word (U64KeyMap); otherwise the full key is stored (FlatKeyMap). Keys outside the box are never
/// stored: find() answers Empty for them, insert / assign throw (a caller bug). With with_level = false the
/// level is ignored (vertex keys).
template <Index Empty = invalid_index>
class GridCellMap {
public:
    struct WideKey {
        std::int64_t x = 0, y = 0, z = 0, level = 0;
        bool operator==(const WideKey& o) const { return x == o.x && y == o.y && z == o.z && level == o.level; }
    };
    GridCellMap(const std::array<std::int64_t, 3>& lo, const std::array<std::int64_t, 3>& hi, std::size_t expected,
                bool with_level = true)
        : lo_(lo), level_bits_(with_level ? 5 : 0) {
        std::uint64_t span = 0;
        for (int a = 0; a < 3; ++a) {
            hi_[a] = hi[a];
            span = std::max<std::uint64_t>(span, hi[a] >= lo[a] ? static_cast<std::uint64_t>(hi[a] - lo[a]) : 0);
        }
        bits_ = 0;
        while (bits_ < 63 && (span >> bits_) != 0) ++bits_;
        packed_ = 3 * bits_ + level_bits_ <= 63;
        if (packed_) narrow_ = U64KeyMap<Empty>(expected);
        else wide_ = FlatKeyMap<WideKey, WordHash<WideKey>, Empty>(expected);
    }
    Index find(const std::array<std::int64_t, 3>& k, int level = 0) const {
        for (int a = 0; a < 3; ++a)
            if (k[a] < lo_[a] || k[a] > hi_[a]) return Empty;
        return packed_ ? narrow_.find(pack(k, level)) : wide_.find(wide(k, level));
    }
    Index insert(const std::array<std::int64_t, 3>& k, int level, Index v) {
        check(k);
        return packed_ ? narrow_.insert(pack(k, level), v) : wide_.insert(wide(k, level), v);
    }
    Index assign(const std::array<std::int64_t, 3>& k, int level, Index v) {
        check(k);
        return packed_ ? narrow_.assign(pack(k, level), v) : wide_.assign(wide(k, level), v);
    }
    std::size_t size() const { return packed_ ? narrow_.size() : wide_.size(); }
    bool packed() const { return packed_; }
    /// Hint that (k, level) will be looked up soon (packed maps only; no effect on the contents).
    void prefetch(const std::array<std::int64_t, 3>& k, int level = 0) const {
        if (!packed_) return;
        for (int a = 0; a < 3; ++a)
            if (k[a] < lo_[a] || k[a] > hi_[a]) return;
        narrow_.prefetch(pack(k, level));
    }

private:
    void check(const std::array<std::int64_t, 3>& k) const {
        for (int a = 0; a < 3; ++a)
            if (k[a] < lo_[a] || k[a] > hi_[a]) throw Error("internal: grid key outside the key box of its map");
    }
    std::uint64_t pack(const std::array<std::int64_t, 3>& k, int level) const {
        const std::uint64_t x = static_cast<std::uint64_t>(k[0] - lo_[0]), y = static_cast<std::uint64_t>(k[1] - lo_[1]),
                            z = static_cast<std::uint64_t>(k[2] - lo_[2]);
        const std::uint64_t l = level_bits_ ? static_cast<std::uint64_t>(level) & 31u : 0u;
        return ((((z << bits_) | y) << bits_ | x) << level_bits_) | l;
    }
    WideKey wide(const std::array<std::int64_t, 3>& k, int level) const { return {k[0], k[1], k[2], level_bits_ ? level : 0}; }
    std::array<std::int64_t, 3> lo_{}, hi_{};
    int bits_ = 0, level_bits_ = 5;
    bool packed_ = false;
    U64KeyMap<Empty> narrow_{1};
    FlatKeyMap<WideKey, WordHash<WideKey>, Empty> wide_{1};
};

}  // namespace detail
HEXGEN_NAMESPACE_END
