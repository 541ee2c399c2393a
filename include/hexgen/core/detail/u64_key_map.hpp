// hexgen/core/detail/u64_key_map.hpp  (private)
// U64KeyMap: open-addressing hash map from a key packed into one 64-bit word (any value but ~0) to a 32-bit
// value, for the hot loops of the tree and conform stages (vertex welding, cell states). Linear probing,
// power-of-two capacity, load <= 1/2, no erase; inputs: the packed key and the value that find() answers for
// an absent key (Empty); output: find / insert / assign.
#pragma once
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <new>
#include <vector>
#if defined(__linux__)
#include <sys/mman.h>
#endif

#include "../config.hpp"
#include "../types.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail {

inline std::uint64_t u64_mix(std::uint64_t x) {
    x ^= x >> 33;
    x *= 0xff51afd7ed558ccdULL;
    x ^= x >> 33;
    x *= 0xc4ceb9fe1a85ec53ULL;
    x ^= x >> 33;
    return x;
}

/// U64KeyMap: the same open-addressing map for keys packed into one 64-bit word (any value but ~0), key and
/// value in one 16-byte slot (one cache line per probe, 1/2 to 1/3 of FlatKeyMap's memory for grid keys).
/// Raw storage for large hash tables: 2 MB aligned and, on Linux, marked for transparent huge pages when it is
/// large (a fresh table of 10^6 slots otherwise costs thousands of page faults, measured 10-25% of the conform
/// stage on a virtual machine). Trivially copyable T only; copies are explicit deep copies (the conform
/// closure's lookahead copies its maps).
template <class T>
class TableBuffer {
public:
    TableBuffer() = default;
    TableBuffer(TableBuffer&&) noexcept = default;
    TableBuffer& operator=(TableBuffer&&) noexcept = default;
    TableBuffer(const TableBuffer& o) : TableBuffer() {
        if (!o.data_) return;
        allocate(o.n_);
        std::memcpy(static_cast<void*>(data_.get()), static_cast<const void*>(o.data_.get()), o.n_ * sizeof(T));
    }
    TableBuffer& operator=(const TableBuffer& o) {
        if (this != &o) {
            TableBuffer t(o);
            *this = std::move(t);
        }
        return *this;
    }
    explicit TableBuffer(std::size_t n, const T& fill) {
        allocate(n);
        for (std::size_t i = 0; i < n; ++i) data_[i] = fill;
    }
    T& operator[](std::size_t i) { return data_[i]; }
    const T& operator[](std::size_t i) const { return data_[i]; }
    std::size_t size() const { return n_; }

private:
    void allocate(std::size_t n) {
        n_ = n;
        const std::size_t bytes = n * sizeof(T);
        const bool big = bytes >= (std::size_t{4} << 20);
        const std::size_t align = big ? (std::size_t{2} << 20) : alignof(std::max_align_t);
        void* p = std::aligned_alloc(align, (bytes + align - 1) / align * align);
        if (!p) throw std::bad_alloc();
#if defined(__linux__) && defined(MADV_HUGEPAGE)
        if (big) madvise(p, (bytes + align - 1) / align * align, MADV_HUGEPAGE);
#endif
        data_.reset(static_cast<T*>(p));
    }
    struct Free {
        void operator()(T* p) const { std::free(p); }
    };
    std::unique_ptr<T[], Free> data_;
    std::size_t n_ = 0;
};

template <Index Empty = invalid_index>
class U64KeyMap {
public:
    explicit U64KeyMap(std::size_t expected = 16) { rehash(expected * 2 + 16); }
    Index find(std::uint64_t k) const {
        std::size_t i = u64_mix(k) & mask_;
        while (true) {
            const Slot& s = slots_[i];
            if (s.key == k) return s.val;
            if (s.key == free_key) return Empty;
            i = (i + 1) & mask_;
        }
    }
    Index insert(std::uint64_t k, Index v) {
        if ((size_ + 1) * 2 > slots_.size()) rehash(slots_.size() * 2);
        std::size_t i = u64_mix(k) & mask_;
        while (true) {
            Slot& s = slots_[i];
            if (s.key == k) return s.val;
            if (s.key == free_key) {
                s.key = k;
                s.val = v;
                ++size_;
                return v;
            }
            i = (i + 1) & mask_;
        }
    }
    Index assign(std::uint64_t k, Index v) {
        if ((size_ + 1) * 2 > slots_.size()) rehash(slots_.size() * 2);
        std::size_t i = u64_mix(k) & mask_;
        while (true) {
            Slot& s = slots_[i];
            if (s.key == k) {
                const Index old = s.val;
                s.val = v;
                return old;
            }
            if (s.key == free_key) {
                s.key = k;
                s.val = v;
                ++size_;
                return Empty;
            }
            i = (i + 1) & mask_;
        }
    }
    std::size_t size() const { return size_; }
    /// Hint: the slot of k will be read soon (no effect on the contents).
    void prefetch(std::uint64_t k) const { __builtin_prefetch(&slots_[u64_mix(k) & mask_]); }

private:
    static constexpr std::uint64_t free_key = ~std::uint64_t{0};
    struct Slot {
        std::uint64_t key = free_key;
        Index val = Empty;
    };
    void rehash(std::size_t want) {
        std::size_t cap = 16;
        while (cap < want) cap <<= 1;
        TableBuffer<Slot> old = std::move(slots_);
        slots_ = TableBuffer<Slot>(cap, Slot{});
        mask_ = cap - 1;
        size_ = 0;
        for (std::size_t i = 0; i < old.size(); ++i)
            if (old[i].key != free_key) insert(old[i].key, old[i].val);
    }
    TableBuffer<Slot> slots_;
    std::size_t mask_ = 0;
    std::size_t size_ = 0;
};

}  // namespace detail
HEXGEN_NAMESPACE_END
