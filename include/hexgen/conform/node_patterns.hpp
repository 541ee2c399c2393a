// hexgen/conform/node_patterns.hpp
// The 256 refined/unrefined configurations of the 2x2x2 block of cells around a transition node, as a
// compile-time table, and what the coarse-side pillow needs to know about each.
//
// Input: an 8-bit pattern, bit o set when octant o is refined ("fine"). Octant o = x | y<<1 | z<<2, a bit
// of 1 meaning the + side of the node along that axis. Output (NodePatternInfo):
//   coarse components   the unrefined octants grouped by face adjacency through the node (octants that
//                       differ in one bit); one pillow copy of the node is made per component
//   normals             per component, the distinct axis normals (6 bits: +x,-x,+y,-y,+z,-z) of its
//                       transition faces (faces between one of its octants and a refined one), pointing
//                       into the component
//   disk                the component, as a set of triangles of the octahedron (the unit sphere around the
//                       node), is a closed disk: V - E + F = 1 and no pinch at any octahedron vertex
//   straight            its normals never contain +n and -n of one axis (a straight pillow edge exists)
//   pillowable          every coarse component is a straight disk: the node can be pillowed on the coarse
//                       side (Zhang et al. 2013 §2.2; classification derived in shared/notes/two-refinement.md
//                       §4: 128 non-manifold patterns, 24 "screw" patterns that are manifold but twisted)
//   manifold            the transition surface is a manifold disk at the node: fine and coarse octants are
//                       each one disk (trivially true for patterns 0 and 255, which have no transition face)
#pragma once
#include <array>
#include <cstdint>

#include "../core/config.hpp"

HEXGEN_NAMESPACE_BEGIN

struct NodePatternInfo {
    std::int8_t num_components = 0;           ///< coarse components
    std::array<std::int8_t, 8> component{};    ///< component of each coarse octant, -1 for refined ones
    std::array<std::uint8_t, 8> normals{};     ///< per component: bit 2k = +axis k, bit 2k+1 = -axis k
    std::uint8_t disk_mask = 0;                ///< bit c: component c is a closed disk
    std::uint8_t straight_mask = 0;            ///< bit c: component c has no opposite normals
    bool pillowable = true;                    ///< coarse-side pillow possible
    bool manifold = true;                      ///< transition surface is a manifold disk here
};

namespace detail {

/// Cyclic order of the 4 octants around the octahedron vertex (axis k, sign s): the two other bits in
/// the order (0,0) (1,0) (1,1) (0,1).
constexpr int octant_around(int k, int s, int step) {
    const int j = (k + 1) % 3, l = (k + 2) % 3;
    constexpr int a[4] = {0, 1, 1, 0}, b[4] = {0, 0, 1, 1};
    return (s << k) | (a[step] << j) | (b[step] << l);
}

/// Is the set of octants `set` (bit mask over 8 octants, assumed edge-connected) a closed disk?
constexpr bool octant_set_is_disk(unsigned set) {
    if (set == 0 || set == 255) return false;
    int V = 0, E = 0, F = 0;
    for (int o = 0; o < 8; ++o) F += (set >> o) & 1;
    for (int o = 0; o < 8; ++o)
        for (int k = 0; k < 3; ++k) {
            const int p = o ^ (1 << k);
            if (p > o && (((set >> o) & 1) || ((set >> p) & 1))) ++E;
        }
    for (int k = 0; k < 3; ++k)
        for (int s = 0; s < 2; ++s) {
            int members = 0, runs = 0;
            for (int t = 0; t < 4; ++t) {
                const bool in = (set >> octant_around(k, s, t)) & 1;
                const bool prev = (set >> octant_around(k, s, (t + 3) % 4)) & 1;
                members += in;
                runs += in && !prev;
            }
            if (members > 0) ++V;
            if (members > 0 && members < 4 && runs != 1) return false;  // pinch
        }
    return V - E + F == 1;
}

/// Face-connected components of the octants in `set`; comp[o] = -1 outside the set. Returns the count.
constexpr int octant_components(unsigned set, std::array<std::int8_t, 8>& comp) {
    for (auto& c : comp) c = -1;
    int n = 0;
    for (int seed = 0; seed < 8; ++seed) {
        if (!((set >> seed) & 1) || comp[seed] >= 0) continue;
        int stack[8] = {}, top = 0;
        stack[top++] = seed;
        comp[seed] = static_cast<std::int8_t>(n);
        while (top) {
            const int o = stack[--top];
            for (int k = 0; k < 3; ++k) {
                const int p = o ^ (1 << k);
                if (((set >> p) & 1) && comp[p] < 0) {
                    comp[p] = static_cast<std::int8_t>(n);
                    stack[top++] = p;
                }
            }
        }
        ++n;
    }
    return n;
}

constexpr NodePatternInfo classify_node_pattern(unsigned fine) {
    NodePatternInfo info{};
    const unsigned coarse = ~fine & 255u;
    info.num_components = static_cast<std::int8_t>(octant_components(coarse, info.component));
    if (fine == 0 || fine == 255) return info;
    for (int o = 0; o < 8; ++o) {
        const int c = info.component[o];
        if (c < 0) continue;
        for (int k = 0; k < 3; ++k)
            if ((fine >> (o ^ (1 << k))) & 1) info.normals[c] |= static_cast<std::uint8_t>(1u << (2 * k + (((o >> k) & 1) ? 0 : 1)));
    }
    for (int c = 0; c < info.num_components; ++c) {
        unsigned set = 0;
        for (int o = 0; o < 8; ++o)
            if (info.component[o] == c) set |= 1u << o;
        if (octant_set_is_disk(set)) info.disk_mask |= static_cast<std::uint8_t>(1u << c);
        bool straight = true;
        for (int k = 0; k < 3; ++k)
            if (((info.normals[c] >> (2 * k)) & 3u) == 3u) straight = false;
        if (straight) info.straight_mask |= static_cast<std::uint8_t>(1u << c);
    }
    const std::uint8_t all = static_cast<std::uint8_t>((1u << info.num_components) - 1u);
    info.pillowable = info.disk_mask == all && info.straight_mask == all;
    std::array<std::int8_t, 8> fine_comp{};
    const int nf = octant_components(fine, fine_comp);
    info.manifold = info.num_components == 1 && nf == 1 && octant_set_is_disk(coarse) && octant_set_is_disk(fine);
    return info;
}

constexpr std::array<NodePatternInfo, 256> make_node_pattern_table() {
    std::array<NodePatternInfo, 256> t{};
    for (unsigned p = 0; p < 256; ++p) t[p] = classify_node_pattern(p);
    return t;
}

}  // namespace detail

/// The 256-entry table, computed at compile time.
inline constexpr std::array<NodePatternInfo, 256> node_pattern_table = detail::make_node_pattern_table();

/// Table entry of a pattern (bit o set = octant o refined).
constexpr const NodePatternInfo& node_pattern(std::uint8_t fine_octants) { return node_pattern_table[fine_octants]; }

HEXGEN_NAMESPACE_END
