// hexgen/io/detail/mesh_msh_writer.hpp (private)
// Gmsh MSH writer, versions 4.1 ($MeshFormat, $PhysicalNames, $Entities, $Nodes, $Elements) and 2.2
// ($MeshFormat, $PhysicalNames, $Nodes, $Elements), ASCII or binary (host byte order, data size 8).
//
// Input: a validated HexMesh. Output into an AtomicFile:
//   - node tags 1..N in point order; hex element tags 1..H in hex order (type 5), boundary quads (type 3)
//     tags H+1.. grouped by boundary tag;
//   - one volume entity per distinct "region" value with a 3D physical group named "region_<v>" (negative
//     values "region_m<|v|>"); its physical tag is v when every region is >= 1, else the 1-based rank of v.
//     Without a "region" attribute: one volume, physical group 1 named "hexes";
//   - one surface entity per distinct boundary tag, 2D physical group "boundary_<t>", numbered like regions;
//   - every other cell attribute as an $ElementData view (string tag = its name) over all elements, the
//     boundary quads holding 0.
// The 2.2 variant carries the same physical / elementary tags on every element and no $ElementData.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "mesh_common.hpp"
#include "mesh_output.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail::mesh_io {

struct MshGroups {
    ValueGroups regions;              ///< hexes per volume entity (entity tag = index + 1)
    std::vector<int> region_phys;     ///< physical tag of each volume
    std::vector<std::string> region_names;
    ValueGroups tags;                 ///< boundary quads per surface entity
    std::vector<int> tag_phys;
    std::vector<std::string> tag_names;
    std::vector<int> hex_entity;      ///< volume entity (0-based) of each hex
};

inline std::vector<int> msh_physical_tags(const std::vector<std::int32_t>& values) {
    bool positive = true;
    for (auto v : values) positive = positive && v >= 1;
    std::vector<int> p(values.size());
    for (std::size_t i = 0; i < values.size(); ++i) p[i] = positive ? values[i] : static_cast<int>(i + 1);
    return p;
}

inline MshGroups msh_groups(const HexMesh& m) {
    MshGroups g;
    auto it = m.cell_attributes.find("region");
    if (it != m.cell_attributes.end() && !m.hexes.empty()) {
        g.regions = value_groups(it->second);
        g.region_phys = msh_physical_tags(g.regions.values);
        for (auto v : g.regions.values) g.region_names.push_back(set_value_name("region", v));
    } else {
        g.regions.values = {0};
        g.regions.members.resize(1);
        for (Index h = 0; h < m.num_hexes(); ++h) g.regions.members[0].push_back(h);
        g.region_phys = {1};
        g.region_names = {"hexes"};
    }
    g.hex_entity.resize(m.hexes.size());
    for (std::size_t k = 0; k < g.regions.members.size(); ++k)
        for (Index h : g.regions.members[k]) g.hex_entity[h] = static_cast<int>(k);
    g.tags = boundary_tag_groups(m.boundary);
    g.tag_phys = msh_physical_tags(g.tags.values);
    for (auto v : g.tags.values) g.tag_names.push_back(set_value_name("boundary", v));
    return g;
}

inline void write_msh_element_data(const HexMesh& m, OutBuffer& out, bool ascii) {
    // One value per element (hexes 1..H, then the boundary quads, which get 0) so that readers which
    // split the data by element blocks (meshio) see matching lengths.
    const std::size_t nh = m.hexes.size(), ne = nh + m.boundary.size();
    for (const auto& [name, values] : m.cell_attributes) {
        if (name == "region") continue;
        std::string quoted;
        for (char c : name) quoted += (c == '"' ? '\'' : c);
        out << "$ElementData\n1\n\"" << quoted << "\"\n1\n0\n3\n0\n1\n" << ne << '\n';
        for (std::size_t e = 0; e < ne; ++e) {
            const std::int32_t v = e < nh ? values[e] : 0;
            if (ascii) {
                out << std::int64_t(e + 1) << ' ' << v << '\n';
                out.maybe_flush();
            } else {
                out.raw(std::int32_t(e + 1)).raw(double(v));
            }
        }
        if (!ascii) out << '\n';
        out << "$EndElementData\n";
    }
}

inline void write_msh_physical_names(const MshGroups& g, OutBuffer& out) {
    out << "$PhysicalNames\n" << (g.region_names.size() + g.tag_names.size()) << '\n';
    for (std::size_t k = 0; k < g.region_names.size(); ++k) out << "3 " << g.region_phys[k] << " \"" << g.region_names[k] << "\"\n";
    for (std::size_t k = 0; k < g.tag_names.size(); ++k) out << "2 " << g.tag_phys[k] << " \"" << g.tag_names[k] << "\"\n";
    out << "$EndPhysicalNames\n";
}

inline void write_msh41(const HexMesh& m, bool ascii, AtomicFile& file) {
    OutBuffer out(file);
    const MshGroups g = msh_groups(m);
    const std::size_t np = m.points.size(), nh = m.hexes.size(), nq = m.boundary.size();
    out << "$MeshFormat\n4.1 " << (ascii ? 0 : 1) << " 8\n";
    if (!ascii) out.raw(std::int32_t(1)) << '\n';
    out << "$EndMeshFormat\n";
    write_msh_physical_names(g, out);

    Box box = m.bounding_box();
    if (box.empty()) box.lo = box.hi = Point::Zero();
    const std::size_t nv = g.regions.values.size(), ns = g.tags.values.size();
    // $Entities
    out << "$Entities\n";
    auto sz = [&](std::uint64_t v) {
        if (ascii)
            out << v;
        else
            out.raw(v);
    };
    auto i32 = [&](std::int32_t v) {
        if (ascii)
            out << v;
        else
            out.raw(v);
    };
    auto f64 = [&](double v) {
        if (ascii)
            out << v;
        else
            out.raw(v);
    };
    auto sep = [&](char c) {
        if (ascii) out << c;
    };
    sz(0), sep(' '), sz(0), sep(' '), sz(ns), sep(' '), sz(nv), sep('\n');
    auto entity = [&](int tag, int phys) {
        i32(tag);
        for (int k = 0; k < 3; ++k) sep(' '), f64(box.lo[k]);
        for (int k = 0; k < 3; ++k) sep(' '), f64(box.hi[k]);
        sep(' '), sz(1), sep(' '), i32(phys), sep(' '), sz(0), sep('\n');
    };
    for (std::size_t k = 0; k < ns; ++k) entity(static_cast<int>(k + 1), g.tag_phys[k]);
    for (std::size_t k = 0; k < nv; ++k) entity(static_cast<int>(k + 1), g.region_phys[k]);
    if (!ascii) out << '\n';
    out << "$EndEntities\n";

    // $Nodes: one block on volume 1.
    out << "$Nodes\n";
    sz(np ? 1 : 0), sep(' '), sz(np), sep(' '), sz(np ? 1 : 0), sep(' '), sz(np), sep('\n');
    if (np) {
        i32(3), sep(' '), i32(1), sep(' '), i32(0), sep(' '), sz(np), sep('\n');
        if (ascii) {
            for (std::size_t i = 0; i < np; ++i) {
                out << std::uint64_t(i + 1) << '\n';
                out.maybe_flush();
            }
            for (const Point& p : m.points) {
                out << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
                out.maybe_flush();
            }
        } else {
            std::vector<std::uint64_t> tags;
            tags.reserve(std::min<std::size_t>(np, 1 << 20));
            for (std::size_t i = 0; i < np;) {
                tags.clear();
                const std::size_t e = std::min(np, i + (std::size_t(1) << 20));
                for (; i < e; ++i) tags.push_back(i + 1);
                out.write_direct(tags.data(), tags.size() * 8);
            }
            out.write_direct(m.points.data(), np * 24);
            out << '\n';
        }
    }
    out << "$EndNodes\n";

    // $Elements: one block per volume (hexes), one per surface (quads).
    std::size_t blocks = 0;
    for (const auto& mem : g.regions.members) blocks += !mem.empty();
    for (const auto& mem : g.tags.members) blocks += !mem.empty();
    const std::size_t ne = nh + nq;
    out << "$Elements\n";
    sz(blocks), sep(' '), sz(ne), sep(' '), sz(ne ? 1 : 0), sep(' '), sz(ne), sep('\n');
    std::vector<std::uint64_t> rec;
    for (std::size_t k = 0; k < nv; ++k) {
        const auto& mem = g.regions.members[k];
        if (mem.empty()) continue;
        i32(3), sep(' '), i32(static_cast<int>(k + 1)), sep(' '), i32(5), sep(' '), sz(mem.size()), sep('\n');
        rec.clear();
        for (Index h : mem) {
            if (ascii) {
                out << std::int64_t(h) + 1;
                for (Index v : m.hexes[h]) out << ' ' << std::int64_t(v) + 1;
                out << '\n';
                out.maybe_flush();
            } else {
                rec.push_back(std::uint64_t(h) + 1);
                for (Index v : m.hexes[h]) rec.push_back(std::uint64_t(v) + 1);
                if (rec.size() >= (1u << 20)) {
                    out.write_direct(rec.data(), rec.size() * 8);
                    rec.clear();
                }
            }
        }
        if (!ascii) out.write_direct(rec.data(), rec.size() * 8);
    }
    std::uint64_t qtag = nh + 1;
    for (std::size_t k = 0; k < ns; ++k) {
        const auto& mem = g.tags.members[k];
        if (mem.empty()) continue;
        i32(2), sep(' '), i32(static_cast<int>(k + 1)), sep(' '), i32(3), sep(' '), sz(mem.size()), sep('\n');
        for (Index q : mem) {
            sz(qtag++);
            for (Index v : m.boundary[q].nodes) sep(' '), sz(std::uint64_t(v) + 1);
            sep('\n');
            out.maybe_flush();
        }
    }
    if (!ascii) out << '\n';
    out << "$EndElements\n";
    write_msh_element_data(m, out, ascii);
    out.flush();
}

inline void write_msh22(const HexMesh& m, bool ascii, AtomicFile& file) {
    OutBuffer out(file);
    const MshGroups g = msh_groups(m);
    const std::size_t np = m.points.size(), nh = m.hexes.size(), nq = m.boundary.size();
    out << "$MeshFormat\n2.2 " << (ascii ? 0 : 1) << " 8\n";
    if (!ascii) out.raw(std::int32_t(1)) << '\n';
    out << "$EndMeshFormat\n";
    write_msh_physical_names(g, out);
    out << "$Nodes\n" << np << '\n';
    for (std::size_t i = 0; i < np; ++i) {
        const Point& p = m.points[i];
        if (ascii) {
            out << std::uint64_t(i + 1) << ' ' << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
            out.maybe_flush();
        } else {
            out.raw(std::int32_t(i + 1)).raw(p.x()).raw(p.y()).raw(p.z());
        }
    }
    if (!ascii && np) out << '\n';
    out << "$EndNodes\n$Elements\n" << (nh + nq) << '\n';
    if (!ascii && nh) out.raw(std::int32_t(5)).raw(std::int32_t(nh)).raw(std::int32_t(2));
    for (std::size_t h = 0; h < nh; ++h) {
        const int k = g.hex_entity[h];
        if (ascii) {
            out << std::uint64_t(h + 1) << " 5 2 " << g.region_phys[k] << ' ' << (k + 1);
            for (Index v : m.hexes[h]) out << ' ' << std::int64_t(v) + 1;
            out << '\n';
            out.maybe_flush();
        } else {
            std::int32_t rec[11] = {std::int32_t(h + 1), g.region_phys[k], k + 1};
            for (int c = 0; c < 8; ++c) rec[3 + c] = m.hexes[h][c] + 1;
            out.bytes(rec, sizeof rec);
        }
    }
    if (!ascii && nq) out.raw(std::int32_t(3)).raw(std::int32_t(nq)).raw(std::int32_t(2));
    std::uint64_t qtag = nh + 1;
    for (std::size_t k = 0; k < g.tags.values.size(); ++k)
        for (Index q : g.tags.members[k]) {
            if (ascii) {
                out << qtag++ << " 3 2 " << g.tag_phys[k] << ' ' << (k + 1);
                for (Index v : m.boundary[q].nodes) out << ' ' << std::int64_t(v) + 1;
                out << '\n';
                out.maybe_flush();
            } else {
                std::int32_t rec[7] = {std::int32_t(qtag++), g.tag_phys[k], std::int32_t(k + 1)};
                for (int c = 0; c < 4; ++c) rec[3 + c] = m.boundary[q].nodes[c] + 1;
                out.bytes(rec, sizeof rec);
            }
        }
    if (!ascii && nh + nq) out << '\n';
    out << "$EndElements\n";
    // No $ElementData in 2.2: meshio 5.0 cannot read 2.2 files that carry it (it splits the data by
    // the (type, cells) tuples instead of the blocks), and 2.2 is the compatibility format.
    out.flush();
}

}  // namespace detail::mesh_io
HEXGEN_NAMESPACE_END
