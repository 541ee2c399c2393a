// hexgen/io/detail/mesh_inp_writer.hpp (private)
// Abaqus input (.inp) writer.
//
// Input: a validated HexMesh whose boundary quads know their hex and face (write_mesh resolves them).
// Output into an AtomicFile, 1-based numbering:
//   *NODE, NSET=ALL                        every point
//   *ELEMENT, TYPE=C3D8, ELSET=ALL         every hex, VTK corner order (= C3D8 order)
//   *ELSET, ELSET=<attr>_<v>               for every cell attribute with at most max_inp_sets distinct
//                                          values, one set per value (negative v spelled m<|v|>), e.g.
//                                          region_1, level_3; *NSET, NSET=region_<v> the nodes of each region
//   *SURFACE, NAME=boundary_<t>, TYPE=ELEMENT   element-face pairs "hex, S<face+1>" per boundary tag t.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "mesh_common.hpp"
#include "mesh_output.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail::mesh_io {

/// Attributes with more distinct values than this get no per-value element sets in .inp files.
inline constexpr std::size_t max_inp_sets = 1000;

/// An attribute name usable in an Abaqus set name: characters other than letters, digits and '_' become '_',
/// and a leading digit gets an 'a' in front.
inline std::string inp_name(const std::string& s) {
    std::string r;
    for (char c : s) r += ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_') ? c : '_';
    if (r.empty() || (r[0] >= '0' && r[0] <= '9')) r.insert(r.begin(), 'a');
    return r;
}

inline void write_inp_id_list(OutBuffer& out, const std::vector<Index>& ids) {
    for (std::size_t i = 0; i < ids.size(); ++i) {
        out << std::int64_t(ids[i]) + 1;
        out << ((i % 16 == 15 || i + 1 == ids.size()) ? "\n" : ", ");
        out.maybe_flush();
    }
}

inline void write_inp(const HexMesh& m, AtomicFile& file) {
    OutBuffer out(file);
    out << "*HEADING\nhexgen hex mesh: " << m.points.size() << " nodes, " << m.hexes.size() << " C3D8 elements\n";
    out << "*NODE, NSET=ALL\n";
    for (std::size_t i = 0; i < m.points.size(); ++i) {
        const Point& p = m.points[i];
        out << std::uint64_t(i + 1) << ", " << p.x() << ", " << p.y() << ", " << p.z() << '\n';
        out.maybe_flush();
    }
    out << "*ELEMENT, TYPE=C3D8, ELSET=ALL\n";
    for (std::size_t h = 0; h < m.hexes.size(); ++h) {
        out << std::uint64_t(h + 1);
        for (Index v : m.hexes[h]) out << ", " << std::int64_t(v) + 1;
        out << '\n';
        out.maybe_flush();
    }
    for (const auto& [name, values] : m.cell_attributes) {
        const ValueGroups g = value_groups(values);
        if (g.values.size() > max_inp_sets) continue;
        for (std::size_t k = 0; k < g.values.size(); ++k) {
            out << "*ELSET, ELSET=" << set_value_name(inp_name(name), g.values[k]) << '\n';
            write_inp_id_list(out, g.members[k]);
        }
        if (name == "region") {
            std::vector<char> used(m.points.size());
            std::vector<Index> nodes;
            for (std::size_t k = 0; k < g.values.size(); ++k) {
                std::fill(used.begin(), used.end(), 0);
                for (Index h : g.members[k])
                    for (Index v : m.hexes[h]) used[v] = 1;
                nodes.clear();
                for (std::size_t v = 0; v < used.size(); ++v)
                    if (used[v]) nodes.push_back(static_cast<Index>(v));
                out << "*NSET, NSET=" << set_value_name(name, g.values[k]) << '\n';
                write_inp_id_list(out, nodes);
            }
        }
    }
    const ValueGroups tags = boundary_tag_groups(m.boundary);
    for (std::size_t k = 0; k < tags.values.size(); ++k) {
        out << "*SURFACE, NAME=" << set_value_name("boundary", tags.values[k]) << ", TYPE=ELEMENT\n";
        for (Index q : tags.members[k]) {
            const BoundaryQuad& b = m.boundary[q];
            out << std::int64_t(b.hex) + 1 << ", S" << int(b.face) + 1 << '\n';
            out.maybe_flush();
        }
    }
    out.flush();
}

}  // namespace detail::mesh_io
HEXGEN_NAMESPACE_END
