// hexgen/io/detail/mesh_inp_reader.hpp (private)
// Abaqus input (.inp) reader.
//
// Input: the file's bytes. Keywords are case-insensitive; "**" lines are comments. Reads *NODE (2D nodes
// get z = 0), *ELEMENT (C3D8, C3D8R, C3D8I, C3D8H, ... are hexes; other types are counted as skipped;
// data lines continue after a trailing comma), *ELSET (lists of ids / set names, GENERATE), *SURFACE
// TYPE=ELEMENT ("element or set, S1..S6"). Everything else is skipped. Output: a HexMesh with
//   - the points (node ids mapped to indices in file order), the hexes in file order;
//   - cell attributes from element sets named "<attr>_<v>" (v spelled m<|v|> when negative) whose sets for
//     one <attr> cover every hex exactly once (e.g. region_1, region_2 -> "region"); names are lower-cased;
//   - boundary quads from the surfaces: hex, face (Sk -> k-1), corners from the face table, tag from a
//     "boundary_<t>" name, otherwise the 1-based rank of the surface.
#pragma once
#include <cstdint>
#include <map>
#include <string>
#include <unordered_map>
#include <vector>

#include "mesh_common.hpp"
#include "mesh_input.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail::mesh_io {

/// Nodes of an Abaqus element type (0 = unknown); hex = true for the 8-node bricks.
inline int inp_nodes_per_element(const std::string& type_lower, bool& hex) {
    hex = false;
    const std::string& t = type_lower;
    if (t.rfind("c3d8", 0) == 0 || t.rfind("dc3d8", 0) == 0 || t.rfind("sc8", 0) == 0) {
        hex = t == "c3d8" || t == "c3d8r" || t == "c3d8i" || t == "c3d8h" || t == "c3d8rh" || t == "c3d8ih" || t == "dc3d8" ||
              t == "c3d8t" || t == "c3d8rt" || t == "c3d8ht";
        return 8;
    }
    if (t.rfind("c3d20", 0) == 0 || t.rfind("dc3d20", 0) == 0) return 20;
    if (t.rfind("c3d10", 0) == 0 || t.rfind("dc3d10", 0) == 0) return 10;
    if (t.rfind("c3d4", 0) == 0 || t.rfind("dc3d4", 0) == 0) return 4;
    if (t.rfind("c3d6", 0) == 0 || t.rfind("dc3d6", 0) == 0) return 6;
    if (t.rfind("c3d15", 0) == 0) return 15;
    if (t.rfind("c3d5", 0) == 0) return 5;
    if (t.rfind("s4", 0) == 0 || t.rfind("cpe4", 0) == 0 || t.rfind("cps4", 0) == 0 || t.rfind("m3d4", 0) == 0 || t.rfind("r3d4", 0) == 0) return 4;
    if (t.rfind("s3", 0) == 0 || t.rfind("cpe3", 0) == 0 || t.rfind("cps3", 0) == 0 || t.rfind("m3d3", 0) == 0 || t.rfind("r3d3", 0) == 0) return 3;
    if (t.rfind("s8", 0) == 0 || t.rfind("cpe8", 0) == 0 || t.rfind("cps8", 0) == 0) return 8;
    if (t.rfind("b31", 0) == 0 || t.rfind("t3d2", 0) == 0) return 2;
    return 0;
}

/// Splits an Abaqus line at commas, trimming blanks; empty trailing field dropped.
inline void inp_fields(std::string_view line, std::vector<std::string_view>& out) {
    out.clear();
    std::size_t s = 0;
    for (;;) {
        const std::size_t c = line.find(',', s);
        std::string_view f = line.substr(s, c == std::string_view::npos ? std::string_view::npos : c - s);
        while (!f.empty() && (f.front() == ' ' || f.front() == '\t')) f.remove_prefix(1);
        while (!f.empty() && (f.back() == ' ' || f.back() == '\t' || f.back() == '\r')) f.remove_suffix(1);
        if (c == std::string_view::npos) {
            if (!f.empty()) out.push_back(f);
            return;
        }
        out.push_back(f);
        s = c + 1;
    }
}

inline HexMesh read_inp(const std::vector<char>& bytes, const std::string& file, ReadStats& stats) {
    MeshCursor cur(bytes.data(), bytes.data() + bytes.size(), file);
    stats.format = "inp";
    HexMesh mesh;
    std::unordered_map<std::int64_t, Index> node_of_id, hex_of_id;
    std::vector<std::int64_t> hex_nodes_raw;  // 8 node ids per hex, resolved at the end
    std::map<std::string, std::vector<std::int64_t>> elsets;  // lower-case name -> element ids
    struct Surface {
        std::string name;
        std::vector<std::pair<std::string, int>> faces;  // element id or set name, face 1..6
    };
    std::vector<Surface> surfaces;

    enum class Mode { none, node, element, elset, surface } mode = Mode::none;
    std::string elem_type, elem_set, cur_set;
    bool elem_hex = false, generate = false;
    int elem_nodes = 0;
    std::vector<std::int64_t> pending;  // element record being assembled
    std::vector<std::string_view> f;
    const char* pending_at = nullptr;

    auto parse_int = [&](std::string_view s, const char* at, const char* what) -> std::int64_t {
        std::int64_t v = 0;
        auto r = std::from_chars(s.data(), s.data() + s.size(), v);
        if (s.empty() || r.ec != std::errc() || r.ptr != s.data() + s.size()) cur.fail(std::string("expected ") + what + ", got \"" + std::string(s) + "\"", at);
        return v;
    };
    auto parse_real = [&](std::string_view s, const char* at) -> double {
        MeshCursor c(s.data(), s.data() + s.size(), cur.file());
        double v = 0;
        try {
            v = c.real();
        } catch (const Error&) {
            cur.fail("expected a coordinate, got \"" + std::string(s) + "\"", at);
        }
        return v;
    };
    auto finish_element = [&] {
        if (pending.empty()) return;
        const std::int64_t id = pending[0];
        if (elem_hex) {
            if (!hex_of_id.emplace(id, static_cast<Index>(mesh.hexes.size())).second) cur.fail("element " + std::to_string(id) + " defined twice", pending_at);
            mesh.hexes.push_back(Hex{});
            hex_nodes_raw.insert(hex_nodes_raw.end(), pending.begin() + 1, pending.begin() + 9);
        } else {
            ++stats.skipped[elem_type.empty() ? "unknown" : elem_type];
        }
        if (!elem_set.empty()) elsets[elem_set].push_back(id);
        pending.clear();
    };

    while (!cur.at_end()) {
        const char* at = cur.pos();
        const std::string_view line = cur.line();
        if (line.empty()) continue;
        if (line.size() >= 2 && line[0] == '*' && line[1] == '*') continue;
        if (line[0] == '*') {
            if (mode == Mode::element) {
                if (!pending.empty()) cur.fail("element record is incomplete", pending_at);
            }
            inp_fields(line.substr(1), f);
            const std::string kw = f.empty() ? std::string() : to_lower(f[0]);
            std::map<std::string, std::string> params;
            for (std::size_t i = 1; i < f.size(); ++i) {
                const auto eq = f[i].find('=');
                std::string k = to_lower(f[i].substr(0, eq));
                while (!k.empty() && k.back() == ' ') k.pop_back();
                std::string v = eq == std::string_view::npos ? std::string() : std::string(f[i].substr(eq + 1));
                while (!v.empty() && v.front() == ' ') v.erase(v.begin());
                params[k] = v;
            }
            mode = Mode::none;
            if (kw == "node") {
                mode = Mode::node;
            } else if (kw == "element") {
                mode = Mode::element;
                elem_type = to_lower(params["type"]);
                elem_set = to_lower(params["elset"]);
                elem_nodes = inp_nodes_per_element(elem_type, elem_hex);
                if (elem_type.empty()) cur.fail("*ELEMENT without TYPE", at);
            } else if (kw == "elset") {
                mode = Mode::elset;
                cur_set = to_lower(params["elset"]);
                generate = params.count("generate") > 0;
                if (cur_set.empty()) cur.fail("*ELSET without ELSET=", at);
                elsets[cur_set];
            } else if (kw == "surface") {
                const std::string type = to_lower(params["type"]);
                if (type.empty() || type == "element") {
                    mode = Mode::surface;
                    surfaces.push_back({to_lower(params["name"]), {}});
                }
            }
            continue;
        }
        switch (mode) {
            case Mode::none: break;
            case Mode::node: {
                inp_fields(line, f);
                if (f.size() < 3) cur.fail("a *NODE line needs an id and 2 or 3 coordinates", at);
                const std::int64_t id = parse_int(f[0], at, "a node id");
                if (!node_of_id.emplace(id, static_cast<Index>(mesh.points.size())).second) cur.fail("node " + std::to_string(id) + " defined twice", at);
                mesh.points.emplace_back(parse_real(f[1], at), parse_real(f[2], at), f.size() > 3 ? parse_real(f[3], at) : 0.0);
                break;
            }
            case Mode::element: {
                inp_fields(line, f);
                if (pending.empty()) pending_at = at;
                for (auto s : f) pending.push_back(parse_int(s, at, "an element or node id"));
                const bool more = !line.empty() && line.back() == ',';
                if (elem_nodes > 0) {
                    if (static_cast<int>(pending.size()) > elem_nodes + 1) cur.fail("too many nodes for element type " + elem_type, at);
                    if (static_cast<int>(pending.size()) == elem_nodes + 1) finish_element();
                } else if (!more) {
                    finish_element();
                }
                break;
            }
            case Mode::elset: {
                inp_fields(line, f);
                auto& set = elsets[cur_set];
                if (generate) {
                    if (f.size() < 2) cur.fail("GENERATE needs start, end[, step]", at);
                    const std::int64_t a = parse_int(f[0], at, "an element id"), b = parse_int(f[1], at, "an element id");
                    const std::int64_t s = f.size() > 2 ? parse_int(f[2], at, "a step") : 1;
                    if (s <= 0 || b < a) cur.fail("bad GENERATE range", at);
                    if ((b - a) / s > static_cast<std::int64_t>(bytes.size())) cur.fail("GENERATE range larger than the mesh can be", at);
                    for (std::int64_t i = a; i <= b; i += s) set.push_back(i);
                } else {
                    for (auto s : f) {
                        if (!s.empty() && (std::isdigit(static_cast<unsigned char>(s[0])) || s[0] == '-')) {
                            set.push_back(parse_int(s, at, "an element id"));
                        } else {
                            auto it = elsets.find(to_lower(s));
                            if (it == elsets.end()) cur.fail("unknown element set \"" + std::string(s) + "\"", at);
                            if (&it->second != &set) set.insert(set.end(), it->second.begin(), it->second.end());
                        }
                    }
                }
                break;
            }
            case Mode::surface: {
                inp_fields(line, f);
                if (f.size() < 2) cur.fail("a *SURFACE line needs an element (or set) and a face S1..S6", at);
                const std::string face = to_lower(f[1]);
                if (face.size() != 2 || face[0] != 's' || face[1] < '1' || face[1] > '6') cur.fail("face \"" + std::string(f[1]) + "\" is not S1..S6", at);
                surfaces.back().faces.emplace_back(to_lower(f[0]), face[1] - '0');
                break;
            }
        }
    }
    if (!pending.empty()) cur.fail("element record is incomplete at the end of the file", pending_at);

    // hex corners
    for (std::size_t h = 0; h < mesh.hexes.size(); ++h)
        for (int k = 0; k < 8; ++k) {
            auto it = node_of_id.find(hex_nodes_raw[h * 8 + k]);
            if (it == node_of_id.end())
                throw Error("element uses undefined node " + std::to_string(hex_nodes_raw[h * 8 + k]), {file, -1, -1, static_cast<std::int64_t>(h)});
            mesh.hexes[h][k] = it->second;
        }

    // attributes from "<attr>_<v>" element sets covering every hex once
    std::map<std::string, std::vector<std::pair<std::int32_t, const std::vector<std::int64_t>*>>> by_attr;
    for (const auto& [name, ids] : elsets)
        if (auto pv = parse_set_value_name(name)) by_attr[pv->first].emplace_back(pv->second, &ids);
    for (const auto& [attr, sets] : by_attr) {
        if (mesh.hexes.empty()) break;
        std::vector<std::int32_t> a(mesh.hexes.size());
        std::vector<char> seen(mesh.hexes.size(), 0);
        bool ok = true;
        std::size_t covered = 0;
        for (const auto& [value, ids] : sets) {
            for (std::int64_t id : *ids) {
                auto it = hex_of_id.find(id);
                if (it == hex_of_id.end()) continue;
                if (seen[it->second]) ok = false;
                seen[it->second] = 1;
                a[it->second] = value;
                ++covered;
            }
        }
        if (ok && covered == mesh.hexes.size()) mesh.cell_attributes[attr] = std::move(a);
    }

    // boundary quads from element surfaces
    for (std::size_t s = 0; s < surfaces.size(); ++s) {
        std::int32_t tag = static_cast<std::int32_t>(s + 1);
        if (auto pv = parse_set_value_name(surfaces[s].name); pv && pv->first == "boundary") tag = pv->second;
        for (const auto& [ref, face] : surfaces[s].faces) {
            std::vector<std::int64_t> one;
            const std::vector<std::int64_t>* ids = nullptr;
            if (!ref.empty() && (std::isdigit(static_cast<unsigned char>(ref[0])) || ref[0] == '-')) {
                one.push_back(parse_int(ref, cur.begin(), "an element id"));
                ids = &one;
            } else {
                auto it = elsets.find(ref);
                if (it == elsets.end()) throw Error("*SURFACE refers to unknown element set \"" + ref + "\"", {file});
                ids = &it->second;
            }
            for (std::int64_t id : *ids) {
                auto it = hex_of_id.find(id);
                if (it == hex_of_id.end()) continue;
                BoundaryQuad b;
                b.hex = it->second;
                b.face = static_cast<std::int8_t>(face - 1);
                b.nodes = mesh.face(b.hex, face - 1);
                b.tag = tag;
                mesh.boundary.push_back(b);
            }
        }
    }
    return mesh;
}

}  // namespace detail::mesh_io
HEXGEN_NAMESPACE_END
