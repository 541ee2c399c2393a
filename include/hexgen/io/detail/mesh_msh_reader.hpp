// hexgen/io/detail/mesh_msh_reader.hpp (private)
// Gmsh MSH reader: versions 4.1 and 2.2, ASCII and binary (either byte order, detected from the
// binary "1" of $MeshFormat).
//
// Input: the file's bytes. Reads $MeshFormat, $PhysicalNames, $Entities (4.1), $Nodes, $Elements and
// $ElementData; other sections are skipped. Output: a HexMesh with
//   - the points in file order (node tags mapped to indices, any numbering);
//   - the 8-node hexahedra (type 5) in element-tag order; other element types counted in ReadStats::skipped;
//   - "region" from the hexes' 3D physical group: the value encoded in a "region_<v>" name, otherwise the
//     physical tag (no attribute when the only group is hexgen's "hexes" or there is none);
//   - boundary quads from the 4-node quadrangles (type 3), tag from the 2D physical group ("boundary_<t>"
//     name or physical tag, 0 without one);
//   - single-component $ElementData views with integer values on every hex as cell attributes.
#pragma once
#include <algorithm>
#include <cstdint>
#include <map>
#include <numeric>
#include <string>
#include <unordered_map>
#include <vector>

#include "mesh_common.hpp"
#include "mesh_input.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail::mesh_io {

/// Nodes per element of the Gmsh element types (0 = unknown).
inline int msh_nodes_per_element(int type) {
    static constexpr int table[] = {0, 2, 3, 4, 4, 8, 6, 5, 3, 6, 9, 10, 27, 18, 14, 1, 8, 20, 15, 13, 9, 10, 12, 15, 15, 21, 4, 5, 6, 20, 35, 56};
    if (type >= 0 && type < static_cast<int>(sizeof table / sizeof table[0])) return table[type];
    if (type == 92) return 64;
    if (type == 93) return 125;
    return 0;
}
inline std::string msh_type_name(int type) {
    switch (type) {
        case 1: return "line";
        case 2: return "triangle";
        case 3: return "quad";
        case 4: return "tetra";
        case 6: return "wedge";
        case 7: return "pyramid";
        case 15: return "vertex";
        default: return "gmsh_type_" + std::to_string(type);
    }
}

struct MshReader {
    MeshCursor& cur;
    bool binary = false, swap = false;
    int size_t_bytes = 8;

    std::int64_t sz(const char* what) {
        if (!binary) return cur.integer<std::int64_t>(what);
        if (size_t_bytes == 4) return cur.binary<std::uint32_t>(swap);
        const std::uint64_t v = cur.binary<std::uint64_t>(swap);
        if (v > (std::uint64_t(1) << 62)) cur.fail_binary(std::string("implausible ") + what);
        return static_cast<std::int64_t>(v);
    }
    std::int64_t i32(const char* what) { return binary ? cur.binary<std::int32_t>(swap) : cur.integer<std::int64_t>(what); }
    double f64(const char* what) { return binary ? cur.binary<double>(swap) : cur.real(what); }
    [[noreturn]] void fail(const std::string& msg) { binary ? cur.fail_binary(msg) : cur.fail(msg); }
    /// Bytes an item needs at least (for count checks).
    std::size_t min_bytes(std::size_t binary_bytes, std::size_t text_bytes) const { return binary ? binary_bytes : text_bytes; }
};

inline HexMesh read_msh(const std::vector<char>& bytes, const std::string& file, ReadStats& stats) {
    MeshCursor cur(bytes.data(), bytes.data() + bytes.size(), file);
    MshReader in{cur};
    HexMesh mesh;
    double version = 0;

    std::map<std::pair<int, std::int64_t>, std::string> phys_names;           // (dim, phys) -> name
    std::map<std::pair<int, std::int64_t>, std::int64_t> entity_phys;         // (dim, entity) -> first phys (4.1)
    std::vector<std::int64_t> node_tags;
    std::vector<std::int64_t> hex_tags, hex_phys;  // per hex: element tag, physical tag (-1 none)
    std::vector<std::int64_t> quad_tags, quad_phys;
    std::vector<Quad> quad_nodes_raw;  // node tags until mapped
    std::vector<std::array<std::int64_t, 8>> hex_nodes_raw;
    struct Data {
        std::string name;
        std::vector<std::int64_t> tags;
        std::vector<double> values;
    };
    std::vector<Data> element_data;
    bool have_format = false;

    auto end_section = [&](std::string_view name) {
        const std::string key = "$End" + std::string(name);
        const char* p = std::search(cur.pos(), cur.end(), key.begin(), key.end());
        if (p == cur.end()) cur.fail("missing " + key);
        cur.seek(p + key.size());
    };

    auto read_nodes_41 = [&] {
        const auto blocks = in.sz("a node block count");
        const auto total = in.sz("a node count");
        in.sz("a node tag");
        in.sz("a node tag");
        cur.check_count(total, in.min_bytes(32, 8), "node", in.binary);
        cur.check_count(blocks, in.min_bytes(20, 8), "node block", in.binary);
        mesh.points.reserve(static_cast<std::size_t>(total));
        node_tags.reserve(static_cast<std::size_t>(total));
        for (std::int64_t b = 0; b < blocks; ++b) {
            const auto dim = in.i32("an entity dimension");
            in.i32("an entity tag");
            const auto parametric = in.i32("a parametric flag");
            const auto n = in.sz("a node count");
            cur.check_count(n, in.min_bytes(32, 8), "node", in.binary);
            const int extra = parametric ? static_cast<int>(std::clamp<std::int64_t>(dim, 0, 3)) : 0;
            const std::size_t first = node_tags.size();
            for (std::int64_t i = 0; i < n; ++i) node_tags.push_back(in.sz("a node tag"));
            if (in.binary && !in.swap && extra == 0) {
                cur.check_count(n, 24, "node coordinate triple", true);
                const std::size_t old = mesh.points.size();
                mesh.points.resize(old + static_cast<std::size_t>(n));
                std::memcpy(static_cast<void*>(mesh.points.data() + old), cur.pos(), static_cast<std::size_t>(n) * 24);
                cur.skip_bytes(static_cast<std::size_t>(n) * 24);
            } else {
                for (std::int64_t i = 0; i < n; ++i) {
                    const double x = in.f64("a coordinate"), y = in.f64("a coordinate"), z = in.f64("a coordinate");
                    for (int e = 0; e < extra; ++e) in.f64("a parametric coordinate");
                    mesh.points.emplace_back(x, y, z);
                }
            }
            (void)first;
        }
        if (static_cast<std::int64_t>(node_tags.size()) != total) in.fail("$Nodes holds a different number of nodes than announced");
    };

    auto add_element = [&](int type, std::int64_t tag, std::int64_t phys, const std::int64_t* nodes) {
        if (type == 5) {
            std::array<std::int64_t, 8> h;
            std::copy(nodes, nodes + 8, h.begin());
            hex_nodes_raw.push_back(h);
            hex_tags.push_back(tag);
            hex_phys.push_back(phys);
        } else if (type == 3) {
            Quad q;
            for (int k = 0; k < 4; ++k) q[k] = static_cast<Index>(std::clamp<std::int64_t>(nodes[k], INT32_MIN, INT32_MAX));
            quad_nodes_raw.push_back(q);
            quad_tags.push_back(tag);
            quad_phys.push_back(phys);
        } else {
            ++stats.skipped[msh_type_name(type)];
        }
    };

    auto read_elements_41 = [&] {
        const auto blocks = in.sz("an element block count");
        const auto total = in.sz("an element count");
        in.sz("an element tag");
        in.sz("an element tag");
        cur.check_count(total, in.min_bytes(16, 4), "element", in.binary);
        cur.check_count(blocks, in.min_bytes(20, 8), "element block", in.binary);
        std::int64_t nodes[128];
        for (std::int64_t b = 0; b < blocks; ++b) {
            const auto dim = in.i32("an entity dimension");
            const auto entity = in.i32("an entity tag");
            const auto type = static_cast<int>(in.i32("an element type"));
            const auto n = in.sz("an element count");
            const int nn = msh_nodes_per_element(type);
            if (nn == 0) in.fail("unknown element type " + std::to_string(type));
            cur.check_count(n, in.min_bytes(8 * (nn + 1), 2 * (nn + 1)), "element", in.binary);
            auto it = entity_phys.find({static_cast<int>(dim), entity});
            const std::int64_t phys = it == entity_phys.end() ? -1 : it->second;
            if (type == 5) {
                hex_nodes_raw.reserve(hex_nodes_raw.size() + static_cast<std::size_t>(n));
                hex_tags.reserve(hex_tags.size() + static_cast<std::size_t>(n));
                hex_phys.reserve(hex_phys.size() + static_cast<std::size_t>(n));
            }
            for (std::int64_t e = 0; e < n; ++e) {
                const auto tag = in.sz("an element tag");
                for (int k = 0; k < nn; ++k) nodes[k] = in.sz("a node tag");
                add_element(type, tag, phys, nodes);
            }
        }
    };

    auto read_entities_41 = [&] {
        std::int64_t counts[4];
        for (auto& c : counts) c = in.sz("an entity count");
        for (int dim = 0; dim < 4; ++dim) {
            cur.check_count(counts[dim], in.min_bytes(dim == 0 ? 36 : 68, 8), "entity", in.binary);
            for (std::int64_t e = 0; e < counts[dim]; ++e) {
                const auto tag = in.i32("an entity tag");
                for (int k = 0; k < (dim == 0 ? 3 : 6); ++k) in.f64("a bounding box coordinate");
                const auto np = in.sz("a physical tag count");
                cur.check_count(np, in.min_bytes(4, 2), "physical tag", in.binary);
                for (std::int64_t k = 0; k < np; ++k) {
                    const auto p = in.i32("a physical tag");
                    if (k == 0) entity_phys[{dim, tag}] = p;
                }
                if (dim > 0) {
                    const auto nb = in.sz("a bounding entity count");
                    cur.check_count(nb, in.min_bytes(4, 2), "bounding entity", in.binary);
                    for (std::int64_t k = 0; k < nb; ++k) in.i32("a bounding entity tag");
                }
            }
        }
    };

    auto read_nodes_22 = [&] {
        const auto n = cur.integer<std::int64_t>("a node count");
        cur.skip_line();
        cur.check_count(n, in.min_bytes(28, 8), "node", in.binary);
        mesh.points.reserve(static_cast<std::size_t>(n));
        node_tags.reserve(static_cast<std::size_t>(n));
        for (std::int64_t i = 0; i < n; ++i) {
            node_tags.push_back(in.i32("a node tag"));
            const double x = in.f64("a coordinate"), y = in.f64("a coordinate"), z = in.f64("a coordinate");
            mesh.points.emplace_back(x, y, z);
        }
    };

    auto read_elements_22 = [&] {
        const auto total = cur.integer<std::int64_t>("an element count");
        cur.skip_line();
        cur.check_count(total, in.min_bytes(12, 8), "element", in.binary);
        std::int64_t nodes[128];
        std::int64_t done = 0;
        while (done < total) {
            if (in.binary) {
                const auto type = static_cast<int>(in.i32("an element type"));
                const auto n = in.i32("an element count");
                const auto ntags = in.i32("a tag count");
                const int nn = msh_nodes_per_element(type);
                if (nn == 0) in.fail("unknown element type " + std::to_string(type));
                if (n <= 0 || n > total - done || ntags < 0 || ntags > 64) in.fail("bad element block header");
                cur.check_count(n, static_cast<std::size_t>(4 * (1 + ntags + nn)), "element", true);
                for (std::int64_t e = 0; e < n; ++e) {
                    const auto tag = in.i32("an element tag");
                    std::int64_t phys = -1;
                    for (std::int64_t t = 0; t < ntags; ++t) {
                        const auto v = in.i32("a tag");
                        if (t == 0) phys = v;
                    }
                    for (int k = 0; k < nn; ++k) nodes[k] = in.i32("a node tag");
                    add_element(type, tag, phys > 0 ? phys : -1, nodes);
                }
                done += n;
            } else {
                const auto tag = cur.integer<std::int64_t>("an element tag");
                const auto type = static_cast<int>(cur.integer<std::int64_t>("an element type"));
                const auto ntags = cur.integer<std::int64_t>("a tag count");
                const int nn = msh_nodes_per_element(type);
                if (nn == 0) cur.fail("unknown element type " + std::to_string(type));
                if (ntags < 0 || ntags > 64) cur.fail("bad tag count");
                std::int64_t phys = -1;
                for (std::int64_t t = 0; t < ntags; ++t) {
                    const auto v = cur.integer<std::int64_t>("a tag");
                    if (t == 0) phys = v;
                }
                for (int k = 0; k < nn; ++k) nodes[k] = cur.integer<std::int64_t>("a node tag");
                add_element(type, tag, phys > 0 ? phys : -1, nodes);
                ++done;
            }
        }
    };

    auto read_element_data = [&] {
        Data d;
        const auto ns = cur.integer<std::int64_t>("a string tag count");
        cur.skip_line();
        for (std::int64_t k = 0; k < ns; ++k) {
            std::string_view s = cur.line();
            while (!s.empty() && (s.front() == ' ' || s.front() == '"')) s.remove_prefix(1);
            while (!s.empty() && (s.back() == ' ' || s.back() == '"')) s.remove_suffix(1);
            if (k == 0) d.name = std::string(s);
        }
        const auto nr = cur.integer<std::int64_t>("a real tag count");
        for (std::int64_t k = 0; k < nr; ++k) cur.real("a real tag");
        const auto ni = cur.integer<std::int64_t>("an integer tag count");
        std::int64_t it[8] = {0, 1, 0};
        for (std::int64_t k = 0; k < ni; ++k) {
            const auto v = cur.integer<std::int64_t>("an integer tag");
            if (k < 8) it[k] = v;
        }
        cur.skip_line();
        const std::int64_t comps = it[1], n = it[2];
        cur.check_count(n, in.min_bytes(4 + 8 * static_cast<std::size_t>(std::max<std::int64_t>(comps, 1)), 4), "data entry", in.binary);
        if (comps < 1 || comps > 64) in.fail("bad $ElementData component count");
        for (std::int64_t e = 0; e < n; ++e) {
            const auto tag = in.i32("an element tag");
            double v = 0;
            for (std::int64_t c = 0; c < comps; ++c) {
                const double x = in.f64("a value");
                if (c == 0) v = x;
            }
            if (comps == 1) d.tags.push_back(tag), d.values.push_back(v);
        }
        if (comps == 1 && !d.name.empty()) element_data.push_back(std::move(d));
    };

    while (!cur.at_end()) {
        cur.skip_space();
        if (cur.at_end()) break;
        const char* at = cur.pos();
        const std::string_view sec = cur.line();
        if (sec.empty() || sec[0] != '$') cur.fail("expected a $Section line", at);
        const std::string_view name = sec.substr(1);
        if (name == "MeshFormat") {
            version = cur.real("the MSH version");
            const auto type = cur.integer<std::int64_t>("the file type");
            const auto ds = cur.integer<std::int64_t>("the data size");
            cur.skip_line();
            in.binary = type == 1;
            if (ds != 4 && ds != 8) cur.fail("unsupported data size " + std::to_string(ds));
            in.size_t_bytes = static_cast<int>(ds);
            if (in.binary) {
                const auto one = cur.binary<std::int32_t>();
                if (one == 1)
                    in.swap = false;
                else if (byteswap_value(one) == 1)
                    in.swap = true;
                else
                    cur.fail_binary("bad binary MSH endianness marker");
            }
            if (!(version >= 2.0 && version < 3.0) && version != 4.1)
                cur.fail("MSH version " + std::to_string(version) + " is not supported (2.2 and 4.1 are)", at);
            have_format = true;
            stats.format = version >= 4 ? "msh41" : "msh22";
            stats.binary = in.binary;
        } else if (!have_format) {
            cur.fail("$MeshFormat must come first", at);
        } else if (name == "PhysicalNames") {
            const auto n = cur.integer<std::int64_t>("a physical name count");
            cur.skip_line();
            cur.check_count(n, 6, "physical name");
            for (std::int64_t k = 0; k < n; ++k) {
                const auto dim = cur.integer<std::int64_t>("a dimension");
                const auto tag = cur.integer<std::int64_t>("a physical tag");
                std::string_view s = cur.line();
                while (!s.empty() && (s.front() == ' ' || s.front() == '"' || s.front() == '\t')) s.remove_prefix(1);
                while (!s.empty() && (s.back() == '"' || s.back() == ' ')) s.remove_suffix(1);
                phys_names[{static_cast<int>(dim), tag}] = std::string(s);
            }
        } else if (name == "Entities" && version >= 4) {
            if (!in.binary) cur.skip_space();
            read_entities_41();
        } else if (name == "Nodes") {
            if (version >= 4)
                read_nodes_41();
            else
                read_nodes_22();
        } else if (name == "Elements") {
            if (version >= 4)
                read_elements_41();
            else
                read_elements_22();
        } else if (name == "ElementData") {
            read_element_data();
        } else if (name.rfind("End", 0) == 0) {
            cur.fail("unexpected " + std::string(sec), at);
        }
        if (name != "MeshFormat" || in.binary) end_section(name);
        else end_section(name);
    }
    if (!have_format) cur.fail("not a Gmsh MSH file (no $MeshFormat)", cur.begin());

    // node tags -> indices
    const std::size_t np = node_tags.size();
    bool identity = true;
    for (std::size_t i = 0; i < np && identity; ++i) identity = node_tags[i] == static_cast<std::int64_t>(i + 1);
    std::unordered_map<std::int64_t, Index> tag_index;
    if (!identity) {
        tag_index.reserve(np);
        for (std::size_t i = 0; i < np; ++i) tag_index.emplace(node_tags[i], static_cast<Index>(i));
    }
    auto node_index = [&](std::int64_t tag, std::int64_t element) -> Index {
        if (identity) {
            if (tag < 1 || tag > static_cast<std::int64_t>(np)) cur.fail("element " + std::to_string(element) + " uses unknown node " + std::to_string(tag), cur.begin());
            return static_cast<Index>(tag - 1);
        }
        auto it = tag_index.find(tag);
        if (it == tag_index.end()) cur.fail("element " + std::to_string(element) + " uses unknown node " + std::to_string(tag), cur.begin());
        return it->second;
    };

    // hexes in element-tag order
    std::vector<std::size_t> order(hex_tags.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    if (!std::is_sorted(hex_tags.begin(), hex_tags.end()))
        std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return hex_tags[a] < hex_tags[b]; });
    mesh.hexes.resize(order.size());
    for (std::size_t i = 0; i < order.size(); ++i)
        for (int k = 0; k < 8; ++k) mesh.hexes[i][k] = node_index(hex_nodes_raw[order[i]][k], hex_tags[order[i]]);

    auto decoded = [&](int dim, std::int64_t phys, const char* prefix, bool& named_sentinel) -> std::int64_t {
        auto it = phys_names.find({dim, phys});
        if (it == phys_names.end()) return phys;
        if (dim == 3 && it->second == "hexes") named_sentinel = true;
        auto pv = parse_set_value_name(it->second);
        if (pv && pv->first == prefix) return pv->second;
        return phys;
    };
    bool any_phys = false, sentinel_only = true;
    for (auto p : hex_phys) any_phys = any_phys || p >= 0;
    if (any_phys) {
        std::vector<std::int32_t> region(order.size());
        std::map<std::int64_t, std::int64_t> cache;
        for (std::size_t i = 0; i < order.size(); ++i) {
            const std::int64_t p = hex_phys[order[i]];
            if (p < 0) {
                region[i] = 0;
                sentinel_only = false;
                continue;
            }
            auto c = cache.find(p);
            if (c == cache.end()) {
                bool sentinel = false;
                const std::int64_t v = decoded(3, p, "region", sentinel);
                c = cache.emplace(p, sentinel ? INT64_MIN : v).first;
            }
            if (c->second == INT64_MIN) {
                region[i] = 0;
            } else {
                sentinel_only = false;
                region[i] = static_cast<std::int32_t>(std::clamp<std::int64_t>(c->second, INT32_MIN, INT32_MAX));
            }
        }
        if (!sentinel_only) mesh.cell_attributes["region"] = std::move(region);
    }

    // boundary quads
    std::vector<std::size_t> qorder(quad_tags.size());
    std::iota(qorder.begin(), qorder.end(), std::size_t{0});
    if (!std::is_sorted(quad_tags.begin(), quad_tags.end()))
        std::stable_sort(qorder.begin(), qorder.end(), [&](std::size_t a, std::size_t b) { return quad_tags[a] < quad_tags[b]; });
    mesh.boundary.resize(qorder.size());
    for (std::size_t i = 0; i < qorder.size(); ++i) {
        BoundaryQuad& b = mesh.boundary[i];
        for (int k = 0; k < 4; ++k) b.nodes[k] = node_index(quad_nodes_raw[qorder[i]][k], quad_tags[qorder[i]]);
        const std::int64_t p = quad_phys[qorder[i]];
        bool dummy = false;
        const std::int64_t t = p < 0 ? 0 : decoded(2, p, "boundary", dummy);
        b.tag = static_cast<std::int32_t>(std::clamp<std::int64_t>(t, INT32_MIN, INT32_MAX));
    }

    // element data on every hex with integer values
    if (!element_data.empty() && !mesh.hexes.empty()) {
        std::unordered_map<std::int64_t, std::size_t> hex_of_tag;
        hex_of_tag.reserve(order.size());
        for (std::size_t i = 0; i < order.size(); ++i) hex_of_tag.emplace(hex_tags[order[i]], i);
        for (const Data& d : element_data) {
            std::vector<std::int32_t> a(mesh.hexes.size());
            std::vector<char> seen(mesh.hexes.size(), 0);
            bool ok = true;
            std::size_t count = 0;
            for (std::size_t e = 0; e < d.tags.size() && ok; ++e) {
                auto it = hex_of_tag.find(d.tags[e]);
                if (it == hex_of_tag.end()) continue;
                const double v = d.values[e];
                if (!(v >= INT32_MIN && v <= INT32_MAX) || v != static_cast<double>(static_cast<std::int32_t>(v))) ok = false;
                a[it->second] = static_cast<std::int32_t>(v);
                count += !seen[it->second];
                seen[it->second] = 1;
            }
            if (ok && count == mesh.hexes.size() && d.name != "region") mesh.cell_attributes[d.name] = std::move(a);
        }
    }
    return mesh;
}

}  // namespace detail::mesh_io
HEXGEN_NAMESPACE_END
