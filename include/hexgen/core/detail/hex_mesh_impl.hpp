// Implementation of compute_boundary (private header).
#pragma once
#include <algorithm>
#include <unordered_map>

#include "../hex_mesh.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail {
/// Key of a quad independent of corner order and orientation.
struct QuadKey {
    std::array<Index, 4> v;
    explicit QuadKey(const Quad& q) : v(q) { std::sort(v.begin(), v.end()); }
    bool operator==(const QuadKey& o) const { return v == o.v; }
};
struct QuadKeyHash {
    std::size_t operator()(const QuadKey& k) const noexcept {
        std::uint64_t h = 1469598103934665603ull;
        for (Index i : k.v) h = (h ^ static_cast<std::uint32_t>(i)) * 1099511628211ull;
        return static_cast<std::size_t>(h ^ (h >> 29));
    }
};
}  // namespace detail

inline HexMesh& compute_boundary(HexMesh& mesh) {
    struct Slot {
        Index hex;
        int face;
        int count;
    };
    std::unordered_map<detail::QuadKey, Slot, detail::QuadKeyHash> seen;
    seen.reserve(mesh.hexes.size() * 4);
    for (Index h = 0; h < mesh.num_hexes(); ++h)
        for (int f = 0; f < 6; ++f) {
            auto [it, fresh] = seen.try_emplace(detail::QuadKey(mesh.face(h, f)), Slot{h, f, 0});
            ++it->second.count;
        }
    mesh.boundary.clear();
    for (const auto& [key, s] : seen)
        if (s.count == 1) mesh.boundary.push_back({mesh.face(s.hex, s.face), s.hex, static_cast<std::int8_t>(s.face), 0});
    std::sort(mesh.boundary.begin(), mesh.boundary.end(),
              [](const BoundaryQuad& a, const BoundaryQuad& b) { return a.hex != b.hex ? a.hex < b.hex : a.face < b.face; });
    return mesh;
}

HEXGEN_NAMESPACE_END
