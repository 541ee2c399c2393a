// Private helper of validate.hpp: groups equal integer keys (sorted corner tuples of faces, edges, hexes).
//
// Input: n keys of K sorted point indices (key[0] is the smallest, in [0, num_points)). Output: a
// permutation `order` listing the keys sorted lexicographically (ties by position, so it is
// deterministic), and `group_start`, the start of each run of equal keys in `order` plus a final n.
// Method: counting sort on key[0] (linear), then a small std::sort inside each bucket (parallel).
#pragma once
#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include "../../core/parallel.hpp"
#include "../../core/types.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail {

template <std::size_t K>
struct KeyGroups {
    std::vector<std::uint32_t> order;        ///< key positions, sorted by key
    std::vector<std::uint32_t> group_start;  ///< run starts in order, then order.size()
    std::size_t groups() const { return group_start.empty() ? 0 : group_start.size() - 1; }
    std::size_t size(std::size_t g) const { return group_start[g + 1] - group_start[g]; }
    const std::uint32_t* begin(std::size_t g) const { return order.data() + group_start[g]; }
};

template <std::size_t K>
KeyGroups<K> group_equal_keys(const std::vector<std::array<Index, K>>& keys, Index num_points, int threads) {
    KeyGroups<K> r;
    const std::size_t n = keys.size();
    std::vector<std::uint32_t> start(static_cast<std::size_t>(num_points) + 1, 0);
    for (const auto& k : keys) ++start[static_cast<std::size_t>(k[0]) + 1];
    for (std::size_t b = 1; b < start.size(); ++b) start[b] += start[b - 1];
    r.order.resize(n);
    {
        std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
        for (std::size_t i = 0; i < n; ++i) r.order[fill[static_cast<std::size_t>(keys[i][0])]++] = static_cast<std::uint32_t>(i);
    }
    parallel_for(static_cast<std::size_t>(num_points), threads, [&](std::size_t b) {
        const std::uint32_t lo = start[b], hi = start[b + 1];
        if (hi - lo < 2) return;
        std::sort(r.order.begin() + lo, r.order.begin() + hi, [&](std::uint32_t a, std::uint32_t c) {
            if (keys[a] != keys[c]) return keys[a] < keys[c];
            return a < c;
        });
    }, 4096);
    r.group_start.reserve(n / 2 + 2);
    for (std::size_t i = 0; i < n; ++i)
        if (i == 0 || keys[r.order[i]] != keys[r.order[i - 1]]) r.group_start.push_back(static_cast<std::uint32_t>(i));
    r.group_start.push_back(static_cast<std::uint32_t>(n));
    if (n == 0) r.group_start.clear();
    return r;
}

/// Minimal union-find with path halving (deterministic: the smaller index becomes the root).
struct UnionFind {
    std::vector<std::uint32_t> parent;
    explicit UnionFind(std::size_t n) : parent(n) {
        for (std::size_t i = 0; i < n; ++i) parent[i] = static_cast<std::uint32_t>(i);
    }
    std::uint32_t find(std::uint32_t x) {
        while (parent[x] != x) {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        return x;
    }
    void unite(std::uint32_t a, std::uint32_t b) {
        a = find(a);
        b = find(b);
        if (a == b) return;
        if (a < b) parent[b] = a;
        else parent[a] = b;
    }
};

}  // namespace detail
HEXGEN_NAMESPACE_END
