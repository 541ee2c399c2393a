// hexgen/io/detail/mesh_common.hpp (private)
// Helpers shared by the mesh writers and readers:
//   validate_for_writing   checks a HexMesh before anything is written (hex / quad indices in range,
//                          attribute lengths, boundary faces) and throws hexgen::Error naming the element
//   scaled_jacobians       per-hex scaled Jacobian, computed in parallel (deterministic)
//   resolve_boundary_faces fills BoundaryQuad::hex / face from the quad's corners where unknown
//   value_groups           the hexes of each distinct value of an attribute (sorted values)
//   set_value_name         "name_<v>" with negative values spelled "m<|v|>" (valid Abaqus / Gmsh names)
#pragma once
#include <algorithm>
#include <bit>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "../../core/error.hpp"
#include "../../core/hex_mesh.hpp"
#include "../../core/parallel.hpp"
#include "../../quality/scaled_jacobian.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail::mesh_io {

/// One per-hex array to write: either Int32 or Float64.
struct CellArray {
    std::string name;
    const std::int32_t* ints = nullptr;
    const double* reals = nullptr;
    bool integer = true;  ///< ints (Int32) or reals (Float64)
};

inline void validate_for_writing(const HexMesh& m, const std::filesystem::path& path) {
    const std::string file = path.string();
    const auto np = static_cast<std::int64_t>(m.points.size());
    if (m.points.size() > std::size_t(INT32_MAX) || m.hexes.size() > std::size_t(INT32_MAX))
        throw Error("mesh too large for 32-bit indices", {file});
    for (std::size_t h = 0; h < m.hexes.size(); ++h)
        for (Index v : m.hexes[h])
            if (v < 0 || v >= np)
                throw Error("hex corner index " + std::to_string(v) + " is out of range [0, " + std::to_string(np) + ")",
                            {file, -1, -1, static_cast<std::int64_t>(h)});
    for (const auto& [name, values] : m.cell_attributes) {
        if (values.size() != m.hexes.size())
            throw Error("cell attribute \"" + name + "\" has " + std::to_string(values.size()) + " values for " +
                            std::to_string(m.hexes.size()) + " hexes",
                        {file});
        if (name.empty()) throw Error("cell attribute with an empty name", {file});
    }
    for (std::size_t q = 0; q < m.boundary.size(); ++q) {
        const BoundaryQuad& b = m.boundary[q];
        for (Index v : b.nodes)
            if (v < 0 || v >= np)
                throw Error("boundary quad corner index " + std::to_string(v) + " is out of range",
                            {file, -1, -1, static_cast<std::int64_t>(q)});
        if (b.hex != invalid_index && (b.hex < 0 || b.hex >= m.num_hexes()))
            throw Error("boundary quad hex index " + std::to_string(b.hex) + " is out of range",
                        {file, -1, -1, static_cast<std::int64_t>(q)});
        if (b.face < -1 || b.face > 5)
            throw Error("boundary quad face " + std::to_string(b.face) + " is not in 0..5", {file, -1, -1, static_cast<std::int64_t>(q)});
    }
}

inline std::vector<double> scaled_jacobians(const HexMesh& m, int threads) {
    std::vector<double> sj(m.hexes.size());
    parallel_for(m.hexes.size(), threads, [&](std::size_t h) { sj[h] = scaled_jacobian(m.corners(static_cast<Index>(h))); }, 4096);
    return sj;
}

/// Sorted corner key of a quad, for order-independent matching.
inline std::array<Index, 4> sorted_quad(const Quad& q) {
    std::array<Index, 4> k = q;
    std::sort(k.begin(), k.end());
    return k;
}
struct SortedQuadHash {
    std::size_t operator()(const std::array<Index, 4>& k) const noexcept {
        std::uint64_t h = 1469598103934665603ull;
        for (Index i : k) h = (h ^ static_cast<std::uint32_t>(i)) * 1099511628211ull;
        return static_cast<std::size_t>(h ^ (h >> 29));
    }
};

/// For every quad with an unknown hex or face, finds the hex face with the same corners and sets hex / face.
/// Returns the number of quads left unresolved.
inline std::size_t resolve_boundary_faces(const std::vector<Hex>& hexes, std::vector<BoundaryQuad>& quads) {
    std::unordered_map<std::array<Index, 4>, std::size_t, SortedQuadHash> want;
    for (std::size_t q = 0; q < quads.size(); ++q)
        if (quads[q].hex == invalid_index || quads[q].face < 0) want.emplace(sorted_quad(quads[q].nodes), q);
    if (want.empty()) return 0;
    std::size_t left = want.size();
    for (std::size_t h = 0; h < hexes.size() && left; ++h)
        for (int f = 0; f < 6; ++f) {
            const auto& t = hex_topology::faces[f];
            const Quad face{hexes[h][t[0]], hexes[h][t[1]], hexes[h][t[2]], hexes[h][t[3]]};
            auto it = want.find(sorted_quad(face));
            if (it == want.end()) continue;
            BoundaryQuad& b = quads[it->second];
            if (b.hex == invalid_index || b.face < 0) {
                b.hex = static_cast<Index>(h);
                b.face = static_cast<std::int8_t>(f);
                --left;
            }
        }
    return left;
}

/// Distinct values of an attribute (sorted) with their hexes.
struct ValueGroups {
    std::vector<std::int32_t> values;          ///< sorted distinct values
    std::vector<std::vector<Index>> members;   ///< hexes of each value, increasing
};
inline ValueGroups value_groups(const std::vector<std::int32_t>& attr) {
    ValueGroups g;
    g.values = attr;
    std::sort(g.values.begin(), g.values.end());
    g.values.erase(std::unique(g.values.begin(), g.values.end()), g.values.end());
    g.members.resize(g.values.size());
    for (std::size_t h = 0; h < attr.size(); ++h) {
        const auto k = std::lower_bound(g.values.begin(), g.values.end(), attr[h]) - g.values.begin();
        g.members[k].push_back(static_cast<Index>(h));
    }
    return g;
}

/// "prefix_<v>", negative values as "prefix_m<|v|>".
inline std::string set_value_name(std::string_view prefix, std::int64_t v) {
    std::string s(prefix);
    s += '_';
    if (v < 0) {
        s += 'm';
        s += std::to_string(-v);
    } else {
        s += std::to_string(v);
    }
    return s;
}
/// Inverse of set_value_name: splits "prefix_<v>" / "prefix_m<v>" at the last '_'.
inline std::optional<std::pair<std::string, std::int32_t>> parse_set_value_name(std::string_view name) {
    const auto us = name.rfind('_');
    if (us == std::string_view::npos || us == 0 || us + 1 >= name.size()) return std::nullopt;
    std::string_view num = name.substr(us + 1);
    bool neg = false;
    if (num[0] == 'm' || num[0] == 'M' || num[0] == '-') {
        neg = true;
        num.remove_prefix(1);
    }
    if (num.empty() || num.size() > 10) return std::nullopt;
    std::int64_t v = 0;
    for (char c : num) {
        if (c < '0' || c > '9') return std::nullopt;
        v = v * 10 + (c - '0');
    }
    if (neg) v = -v;
    if (v < INT32_MIN || v > INT32_MAX) return std::nullopt;
    return std::make_pair(std::string(name.substr(0, us)), static_cast<std::int32_t>(v));
}

/// Boundary quads in a stable order: grouped by tag (sorted), original order inside a tag.
inline ValueGroups boundary_tag_groups(const std::vector<BoundaryQuad>& quads) {
    std::vector<std::int32_t> tags(quads.size());
    for (std::size_t q = 0; q < quads.size(); ++q) tags[q] = quads[q].tag;
    return value_groups(tags);
}

}  // namespace detail::mesh_io
HEXGEN_NAMESPACE_END
