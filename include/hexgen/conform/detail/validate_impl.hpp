// Implementation of validate.hpp (private header): validate_mesh, is_conforming, to_json, to_text.
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "../../core/error.hpp"
#include "../../core/parallel.hpp"
#include "../../quality/hex_metrics.hpp"
#include "../../quality/quality_summary.hpp"
#include "../../quality/scaled_jacobian.hpp"
#include "../validate.hpp"
#include "validate_geometry.hpp"
#include "validate_grouping.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail {

inline constexpr std::size_t validate_chunk = 8192;

/// Sorted copy of an index tuple (the order-independent key).
template <std::size_t K>
inline std::array<Index, K> sorted_key(std::array<Index, K> a) {
    // insertion sort: K is 2, 4 or 8
    for (std::size_t i = 1; i < K; ++i)
        for (std::size_t j = i; j > 0 && a[j - 1] > a[j]; --j) std::swap(a[j - 1], a[j]);
    return a;
}

inline void push_example(std::vector<Index>& list, Index id, std::size_t max) {
    if (list.size() < max) list.push_back(id);
}

/// Signed volume contribution of a quad (4 triangles around its centre) relative to origin o, times 6.
inline double quad_volume6(const std::array<Point, 4>& q, const Point& o) {
    const Vec3 a = q[0] - o, b = q[1] - o, c = q[2] - o, d = q[3] - o;
    const Vec3 m = 0.25 * (a + b + c + d);
    return m.dot(a.cross(b)) + m.dot(b.cross(c)) + m.dot(c.cross(d)) + m.dot(d.cross(a));
}

}  // namespace detail

inline MeshValidity validate_mesh(const HexMesh& mesh, const ValidateOptions& opt) {
    using namespace detail;
    MeshValidity v;
    const int T = opt.threads;
    const std::size_t H = mesh.hexes.size(), P = mesh.points.size();
    v.num_points = P;
    v.num_hexes = H;
    v.hanging_nodes_checked = opt.check_hanging_nodes;
    if (H > (std::size_t{1} << 32) / 6 - 1) throw Error("validate_mesh: too many hexes (at most 715827881)");

    // ---- 1. corner indices in range (first offending hex, whatever the thread count)
    {
        const std::size_t chunks = (H + validate_chunk - 1) / validate_chunk;
        std::vector<std::int64_t> bad(chunks, -1);
        parallel_for(chunks, T, [&](std::size_t c) {
            const std::size_t lo = c * validate_chunk, hi = std::min(H, lo + validate_chunk);
            for (std::size_t h = lo; h < hi; ++h)
                for (Index i : mesh.hexes[h])
                    if (i < 0 || static_cast<std::size_t>(i) >= P) {
                        bad[c] = static_cast<std::int64_t>(h);
                        return;
                    }
        }, 1);
        for (std::int64_t b : bad)
            if (b >= 0) {
                Index worst = 0;
                for (Index i : mesh.hexes[static_cast<std::size_t>(b)])
                    if (i < 0 || static_cast<std::size_t>(i) >= P) worst = i;
                throw Error("hex corner index " + std::to_string(worst) + " is out of range (mesh has " +
                                std::to_string(P) + " points)",
                            ErrorLocation{{}, -1, -1, b});
            }
    }

    // ---- 2. element validity and volumes
    enum : std::uint8_t { kDegenerate = 1, kInverted = 2 };
    std::vector<std::uint8_t> flags(H, 0);
    double abs_volume = 0.0;
    {
        const std::size_t chunks = (H + validate_chunk - 1) / validate_chunk;
        std::vector<double> vol(chunks, 0.0), avol(chunks, 0.0);
        parallel_for(chunks, T, [&](std::size_t c) {
            const std::size_t lo = c * validate_chunk, hi = std::min(H, lo + validate_chunk);
            double s = 0.0, a = 0.0;
            for (std::size_t h = lo; h < hi; ++h) {
                const auto P8 = mesh.corners(static_cast<Index>(h));
                const HexJacobian j = hex_jacobian(P8);
                const bool degenerate = j.degenerate || has_repeated_corner(mesh.hexes[h]);
                if (degenerate) flags[h] = kDegenerate;
                else if (!(j.min_jacobian > 0.0)) flags[h] = kInverted;
                const double hv = hex_volume(P8);
                s += hv;
                a += std::abs(hv);
            }
            vol[c] = s;
            avol[c] = a;
        }, 1);
        for (std::size_t c = 0; c < chunks; ++c) {
            v.hex_volume += vol[c];
            abs_volume += avol[c];
        }
    }
    for (std::size_t h = 0; h < H; ++h) {
        if (flags[h] & kDegenerate) {
            ++v.degenerate_hexes;
            push_example(v.example_degenerate_hexes, static_cast<Index>(h), opt.max_examples);
        } else if (flags[h] & kInverted) {
            ++v.inverted_hexes;
            push_example(v.example_inverted_hexes, static_cast<Index>(h), opt.max_examples);
        }
    }
    v.volume_tolerance = opt.volume_relative_tolerance * abs_volume;

    // ---- 3. unused points
    {
        std::vector<std::uint8_t> used(P, 0);
        for (const Hex& h : mesh.hexes)
            for (Index i : h) used[static_cast<std::size_t>(i)] = 1;
        for (std::uint8_t u : used) v.unused_points += u ? 0 : 1;
    }

    // ---- 4. face matching
    std::vector<std::uint32_t> boundary_face_ids;  // h*6 + f, ascending
    {
        std::vector<std::array<Index, 4>> keys(6 * H);
        parallel_for(H, T, [&](std::size_t h) {
            for (int f = 0; f < 6; ++f) keys[6 * h + f] = sorted_key(mesh.face(static_cast<Index>(h), f));
        });
        const KeyGroups<4> g = group_equal_keys(keys, static_cast<Index>(P), T);
        for (std::size_t k = 0; k < g.groups(); ++k) {
            const std::size_t c = g.size(k);
            const std::uint32_t* ids = g.begin(k);
            if (c == 1) {
                boundary_face_ids.push_back(ids[0]);
            } else if (c == 2) {
                ++v.interior_faces;
                const Quad a = mesh.face(static_cast<Index>(ids[0] / 6), static_cast<int>(ids[0] % 6));
                const Quad b = mesh.face(static_cast<Index>(ids[1] / 6), static_cast<int>(ids[1] % 6));
                const auto& key = keys[ids[0]];
                const bool distinct = key[0] != key[1] && key[1] != key[2] && key[2] != key[3];
                if (distinct) {
                    int j = 0;
                    while (j < 4 && b[j] != a[0]) ++j;
                    const bool reversed = j < 4 && b[(j + 1) % 4] == a[3] && b[(j + 3) % 4] == a[1];
                    if (!reversed) ++v.misoriented_interior_faces;
                }
            } else {
                ++v.overshared_faces;
                push_example(v.example_overshared_face_hexes, static_cast<Index>(ids[0] / 6), opt.max_examples);
            }
        }
        std::sort(boundary_face_ids.begin(), boundary_face_ids.end());
        std::sort(v.example_overshared_face_hexes.begin(), v.example_overshared_face_hexes.end());
        v.boundary_faces = boundary_face_ids.size();
    }

    // ---- 5. duplicate hexes
    {
        std::vector<std::array<Index, 8>> keys(H);
        parallel_for(H, T, [&](std::size_t h) { keys[h] = sorted_key(mesh.hexes[h]); });
        const KeyGroups<8> g = group_equal_keys(keys, static_cast<Index>(P), T);
        std::vector<Index> dups;
        for (std::size_t k = 0; k < g.groups(); ++k)
            for (std::size_t i = 1; i < g.size(k); ++i) dups.push_back(static_cast<Index>(g.begin(k)[i]));
        v.duplicate_hexes = dups.size();
        std::sort(dups.begin(), dups.end());
        for (Index d : dups) push_example(v.example_duplicate_hexes, d, opt.max_examples);
    }

    // ---- 6a. the stored boundary list against the computed boundary faces
    v.stored_boundary_quads = mesh.boundary.size();
    if (!mesh.boundary.empty()) {
        std::vector<std::pair<std::array<Index, 4>, std::uint32_t>> computed(boundary_face_ids.size());
        for (std::size_t q = 0; q < boundary_face_ids.size(); ++q) {
            const std::uint32_t f = boundary_face_ids[q];
            computed[q] = {sorted_key(mesh.face(static_cast<Index>(f / 6), static_cast<int>(f % 6))), f};
        }
        std::sort(computed.begin(), computed.end());
        std::vector<std::uint8_t> listed(computed.size(), 0);
        for (const BoundaryQuad& bq : mesh.boundary) {
            bool in_range = true;
            for (Index i : bq.nodes) in_range = in_range && i >= 0 && static_cast<std::size_t>(i) < P;
            const auto key = sorted_key(bq.nodes);
            auto it = std::lower_bound(computed.begin(), computed.end(), std::make_pair(key, std::uint32_t{0}));
            if (!in_range || it == computed.end() || it->first != key) {
                ++v.stored_boundary_not_boundary;
                continue;
            }
            const std::size_t q = static_cast<std::size_t>(it - computed.begin());
            if (listed[q]) {
                ++v.stored_boundary_not_boundary;
                continue;
            }
            listed[q] = 1;
            // outward: the same cyclic order as the hex face (any rotation)
            const Quad ref = mesh.face(static_cast<Index>(it->second / 6), static_cast<int>(it->second % 6));
            int j = 0;
            while (j < 4 && ref[j] != bq.nodes[0]) ++j;
            if (j == 4 || ref[(j + 1) % 4] != bq.nodes[1]) ++v.stored_boundary_inward;
        }
        for (std::uint8_t l : listed) v.stored_boundary_missing += l ? 0 : 1;
    }

    // ---- 6. boundary surface topology
    const std::size_t B = boundary_face_ids.size();
    std::vector<Quad> quads(B);
    for (std::size_t q = 0; q < B; ++q)
        quads[q] = mesh.face(static_cast<Index>(boundary_face_ids[q] / 6), static_cast<int>(boundary_face_ids[q] % 6));
    std::vector<Index> local(P, invalid_index);  // point -> boundary vertex id
    std::vector<std::uint32_t> bverts;            // boundary vertex id -> point
    for (const Quad& q : quads)
        for (Index i : q)
            if (local[static_cast<std::size_t>(i)] == invalid_index) {
                local[static_cast<std::size_t>(i)] = static_cast<Index>(bverts.size());
                bverts.push_back(static_cast<std::uint32_t>(i));
            }
    const std::size_t BV = bverts.size();
    v.boundary_vertices = BV;

    // components through shared vertices, numbered by first quad
    UnionFind uf(BV);
    for (const Quad& q : quads)
        for (int i = 1; i < 4; ++i)
            uf.unite(static_cast<std::uint32_t>(local[static_cast<std::size_t>(q[0])]),
                     static_cast<std::uint32_t>(local[static_cast<std::size_t>(q[i])]));
    std::vector<Index> comp_of_root(BV, invalid_index);
    std::vector<Index> quad_comp(B);
    for (std::size_t q = 0; q < B; ++q) {
        const std::uint32_t r = uf.find(static_cast<std::uint32_t>(local[static_cast<std::size_t>(quads[q][0])]));
        if (comp_of_root[r] == invalid_index) {
            comp_of_root[r] = static_cast<Index>(v.components.size());
            v.components.emplace_back();
        }
        quad_comp[q] = comp_of_root[r];
    }
    auto comp_of_vertex = [&](std::size_t bv) { return comp_of_root[uf.find(static_cast<std::uint32_t>(bv))]; };
    std::vector<std::uint8_t> comp_bad(v.components.size(), 0);
    for (std::size_t q = 0; q < B; ++q) ++v.components[static_cast<std::size_t>(quad_comp[q])].quads;
    for (std::size_t bv = 0; bv < BV; ++bv) ++v.components[static_cast<std::size_t>(comp_of_vertex(bv))].vertices;

    // edges
    {
        std::vector<std::array<Index, 2>> ekeys(4 * B);
        for (std::size_t q = 0; q < B; ++q)
            for (int i = 0; i < 4; ++i) {
                const Index a = quads[q][i], b = quads[q][(i + 1) % 4];
                ekeys[4 * q + i] = {std::min(a, b), std::max(a, b)};
            }
        const KeyGroups<2> g = group_equal_keys(ekeys, static_cast<Index>(P), T);
        for (std::size_t k = 0; k < g.groups(); ++k) {
            const std::uint32_t* ids = g.begin(k);
            const auto& key = ekeys[ids[0]];
            if (key[0] == key[1]) continue;  // collapsed edge of a degenerate quad
            ++v.boundary_edges;
            const std::size_t c = g.size(k);
            const std::size_t comp = static_cast<std::size_t>(comp_of_vertex(static_cast<std::size_t>(local[static_cast<std::size_t>(key[0])])));
            ++v.components[comp].edges;
            bool bad = false;
            if (c == 1) {
                ++v.open_boundary_edges;
                bad = true;
            } else if (c > 2) {
                ++v.nonmanifold_boundary_edges;
                bad = true;
            } else {
                auto forward = [&](std::uint32_t e) { return quads[e / 4][e % 4] == key[0]; };
                if (forward(ids[0]) == forward(ids[1])) {
                    ++v.inconsistent_boundary_edges;
                    bad = true;
                }
            }
            if (bad) comp_bad[comp] = 1;
        }
    }

    // vertex fans: the boundary quads around a vertex, linked through shared edges, must be one fan
    {
        std::vector<std::uint32_t> start(BV + 1, 0), inc(4 * B);
        for (const Quad& q : quads)
            for (Index i : q) ++start[static_cast<std::size_t>(local[static_cast<std::size_t>(i)]) + 1];
        for (std::size_t i = 1; i <= BV; ++i) start[i] += start[i - 1];
        std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
        for (std::size_t q = 0; q < B; ++q)
            for (int i = 0; i < 4; ++i) inc[fill[static_cast<std::size_t>(local[static_cast<std::size_t>(quads[q][i])])]++] = static_cast<std::uint32_t>(4 * q + i);
        std::vector<std::uint8_t> bad_vertex(BV, 0);
        parallel_for(BV, T, [&](std::size_t bv) {
            const std::uint32_t lo = start[bv], hi = start[bv + 1];
            const std::size_t k = hi - lo;
            if (k <= 1) return;
            std::vector<std::array<Index, 2>> wedge(k);
            for (std::size_t w = 0; w < k; ++w) {
                const std::uint32_t e = inc[lo + w];
                const Quad& q = quads[e / 4];
                wedge[w] = {q[(e % 4 + 3) % 4], q[(e % 4 + 1) % 4]};
            }
            UnionFind wf(k);
            for (std::size_t a = 0; a < k; ++a)
                for (std::size_t b = a + 1; b < k; ++b)
                    if (wedge[a][0] == wedge[b][0] || wedge[a][0] == wedge[b][1] || wedge[a][1] == wedge[b][0] ||
                        wedge[a][1] == wedge[b][1])
                        wf.unite(static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(b));
            for (std::size_t a = 1; a < k; ++a)
                if (wf.find(static_cast<std::uint32_t>(a)) != 0) {
                    bad_vertex[bv] = 1;
                    return;
                }
        }, 256);
        std::vector<Index> ex;
        for (std::size_t bv = 0; bv < BV; ++bv)
            if (bad_vertex[bv]) {
                ++v.nonmanifold_boundary_vertices;
                comp_bad[static_cast<std::size_t>(comp_of_vertex(bv))] = 1;
                ex.push_back(static_cast<Index>(bverts[bv]));
            }
        std::sort(ex.begin(), ex.end());
        for (Index i : ex) push_example(v.example_nonmanifold_vertices, i, opt.max_examples);
    }

    // enclosed volume per component and in total (origin at the box centre for accuracy)
    {
        Box box;
        for (std::uint32_t p : bverts) box.extend(mesh.points[p]);
        const Point o = box.empty() ? Point::Zero() : box.center();
        double total = 0.0;
        for (std::size_t q = 0; q < B; ++q) {
            const std::array<Point, 4> c{mesh.points[quads[q][0]], mesh.points[quads[q][1]], mesh.points[quads[q][2]],
                                         mesh.points[quads[q][3]]};
            const double v6 = quad_volume6(c, o) / 6.0;
            v.components[static_cast<std::size_t>(quad_comp[q])].enclosed_volume += v6;
            total += v6;
        }
        v.enclosed_volume = total;
    }
    for (std::size_t c = 0; c < v.components.size(); ++c) {
        auto& bc = v.components[c];
        bc.euler_characteristic = static_cast<std::int64_t>(bc.vertices) - static_cast<std::int64_t>(bc.edges) +
                                  static_cast<std::int64_t>(bc.quads);
        bc.closed_manifold = !comp_bad[c];
    }

    // ---- 7. hanging nodes and coincident vertices (geometric, on the boundary quads)
    if (opt.check_hanging_nodes && B > 0) {
        double h = 0.0;
        for (const Quad& q : quads)
            h += std::max((mesh.points[q[2]] - mesh.points[q[0]]).norm(), (mesh.points[q[3]] - mesh.points[q[1]]).norm());
        h /= static_cast<double>(B);
        PointGrid grid;
        grid.build(mesh.points, bverts, h);
        const std::size_t chunks = (B + 1023) / 1024;
        std::vector<std::vector<std::uint32_t>> hanging(chunks), coincident(chunks);
        parallel_for(chunks, T, [&](std::size_t ch) {
            const std::size_t lo = ch * 1024, hi = std::min(B, lo + 1024);
            for (std::size_t qi = lo; qi < hi; ++qi) {
                const Quad& q = quads[qi];
                const std::array<Point, 4> c{mesh.points[q[0]], mesh.points[q[1]], mesh.points[q[2]], mesh.points[q[3]]};
                const double diag = std::max((c[2] - c[0]).norm(), (c[3] - c[1]).norm());
                const double tol = opt.relative_tolerance * diag, tol2 = tol * tol;
                Point lo_p = c[0], hi_p = c[0];
                for (int i = 1; i < 4; ++i) {
                    lo_p = lo_p.cwiseMin(c[i]);
                    hi_p = hi_p.cwiseMax(c[i]);
                }
                lo_p.array() -= tol;
                hi_p.array() += tol;
                grid.for_each_in_box(lo_p, hi_p, [&](std::uint32_t p) {
                    if (static_cast<Index>(p) == q[0] || static_cast<Index>(p) == q[1] || static_cast<Index>(p) == q[2] ||
                        static_cast<Index>(p) == q[3])
                        return;
                    const Point& x = mesh.points[p];
                    if ((x.array() < lo_p.array()).any() || (x.array() > hi_p.array()).any()) return;
                    if (point_quad_distance_sq(x, c) > tol2) return;
                    double corner = std::numeric_limits<double>::infinity();
                    for (int i = 0; i < 4; ++i) corner = std::min(corner, (x - c[i]).squaredNorm());
                    (corner <= tol2 ? coincident : hanging)[ch].push_back(p);
                });
            }
        });
        auto merge = [](std::vector<std::vector<std::uint32_t>>& parts) {
            std::vector<std::uint32_t> all;
            for (auto& p : parts) all.insert(all.end(), p.begin(), p.end());
            std::sort(all.begin(), all.end());
            all.erase(std::unique(all.begin(), all.end()), all.end());
            return all;
        };
        const std::vector<std::uint32_t> hang = merge(hanging), coin = merge(coincident);
        v.hanging_nodes = hang.size();
        v.coincident_vertices = coin.size();
        for (std::uint32_t p : hang) push_example(v.example_hanging_nodes, static_cast<Index>(p), opt.max_examples);
    }
    return v;
}

inline bool is_conforming(const HexMesh& mesh, int threads) {
    ValidateOptions o;
    o.threads = threads;
    return validate_mesh(mesh, o).conforming();
}

inline std::string to_json(const MeshValidity& v) {
    using detail::json_number;
    auto list = [](const std::vector<Index>& l) {
        std::string s = "[";
        for (std::size_t i = 0; i < l.size(); ++i) {
            if (i) s += ',';
            s += std::to_string(l[i]);
        }
        return s + "]";
    };
    auto b = [](bool x) { return std::string(x ? "true" : "false"); };
    auto n = [](std::size_t x) { return std::to_string(x); };
    std::string o = "{";
    o += "\"ok\":" + b(v.ok()) + ",\"conforming\":" + b(v.conforming()) +
         ",\"boundary_closed_manifold\":" + b(v.boundary_closed_manifold()) + ",\"volumes_match\":" + b(v.volumes_match());
    o += ",\"num_points\":" + n(v.num_points) + ",\"num_hexes\":" + n(v.num_hexes);
    o += ",\"boundary_faces\":" + n(v.boundary_faces) + ",\"interior_faces\":" + n(v.interior_faces) +
         ",\"overshared_faces\":" + n(v.overshared_faces) + ",\"misoriented_interior_faces\":" + n(v.misoriented_interior_faces);
    o += ",\"hanging_nodes_checked\":" + b(v.hanging_nodes_checked) + ",\"hanging_nodes\":" + n(v.hanging_nodes) +
         ",\"coincident_vertices\":" + n(v.coincident_vertices);
    o += ",\"boundary_edges\":" + n(v.boundary_edges) + ",\"open_boundary_edges\":" + n(v.open_boundary_edges) +
         ",\"nonmanifold_boundary_edges\":" + n(v.nonmanifold_boundary_edges) +
         ",\"inconsistent_boundary_edges\":" + n(v.inconsistent_boundary_edges) +
         ",\"boundary_vertices\":" + n(v.boundary_vertices) +
         ",\"nonmanifold_boundary_vertices\":" + n(v.nonmanifold_boundary_vertices);
    o += ",\"stored_boundary_quads\":" + n(v.stored_boundary_quads) +
         ",\"stored_boundary_not_boundary\":" + n(v.stored_boundary_not_boundary) +
         ",\"stored_boundary_inward\":" + n(v.stored_boundary_inward) +
         ",\"stored_boundary_missing\":" + n(v.stored_boundary_missing);
    o += ",\"components\":[";
    for (std::size_t i = 0; i < v.components.size(); ++i) {
        const auto& c = v.components[i];
        o += (i ? ",{" : "{");
        o += "\"quads\":" + n(c.quads) + ",\"edges\":" + n(c.edges) + ",\"vertices\":" + n(c.vertices) +
             ",\"euler_characteristic\":" + std::to_string(c.euler_characteristic) +
             ",\"closed_manifold\":" + b(c.closed_manifold) + ",\"genus\":" + std::to_string(c.genus()) +
             ",\"enclosed_volume\":" + json_number(c.enclosed_volume) + "}";
    }
    o += "]";
    o += ",\"hex_volume\":" + json_number(v.hex_volume) + ",\"enclosed_volume\":" + json_number(v.enclosed_volume) +
         ",\"volume_tolerance\":" + json_number(v.volume_tolerance);
    o += ",\"inverted_hexes\":" + n(v.inverted_hexes) + ",\"degenerate_hexes\":" + n(v.degenerate_hexes) +
         ",\"duplicate_hexes\":" + n(v.duplicate_hexes) + ",\"unused_points\":" + n(v.unused_points);
    o += ",\"examples\":{\"overshared_face_hexes\":" + list(v.example_overshared_face_hexes) +
         ",\"hanging_nodes\":" + list(v.example_hanging_nodes) +
         ",\"nonmanifold_vertices\":" + list(v.example_nonmanifold_vertices) +
         ",\"inverted_hexes\":" + list(v.example_inverted_hexes) +
         ",\"degenerate_hexes\":" + list(v.example_degenerate_hexes) +
         ",\"duplicate_hexes\":" + list(v.example_duplicate_hexes) + "}";
    o += "}";
    return o;
}

inline std::string to_text(const MeshValidity& v) {
    using detail::general_number;
    auto n = [](std::size_t x) { return std::to_string(x); };
    auto ex = [](const std::vector<Index>& l) {
        if (l.empty()) return std::string();
        std::string s = " (e.g.";
        for (Index i : l) {
            s += ' ';
            s += std::to_string(i);
        }
        return s + ")";
    };
    std::string o;
    o += "points: " + n(v.num_points) + "  hexes: " + n(v.num_hexes) + "  unused points: " + n(v.unused_points) + "\n";
    o += "faces: " + n(v.interior_faces) + " interior, " + n(v.boundary_faces) + " boundary, " + n(v.overshared_faces) +
         " shared by 3+ hexes" + ex(v.example_overshared_face_hexes) + ", " + n(v.misoriented_interior_faces) +
         " misoriented\n";
    if (v.hanging_nodes_checked)
        o += "hanging nodes: " + n(v.hanging_nodes) + ex(v.example_hanging_nodes) + "  coincident vertices: " +
             n(v.coincident_vertices) + "\n";
    else
        o += "hanging nodes: not checked\n";
    o += "boundary: " + n(v.boundary_vertices) + " vertices, " + n(v.boundary_edges) + " edges, " + n(v.boundary_faces) +
         " quads; " + n(v.open_boundary_edges) + " open edges, " + n(v.nonmanifold_boundary_edges) +
         " non-manifold edges, " + n(v.inconsistent_boundary_edges) + " inconsistently oriented edges, " +
         n(v.nonmanifold_boundary_vertices) + " non-manifold vertices" + ex(v.example_nonmanifold_vertices) + "\n";
    if (v.stored_boundary_quads)
        o += "stored boundary quads: " + n(v.stored_boundary_quads) + " (" + n(v.stored_boundary_not_boundary) +
             " not a boundary face or repeated, " + n(v.stored_boundary_inward) + " inward, " +
             n(v.stored_boundary_missing) + " boundary faces missing)\n";
    o += "boundary components: " + n(v.components.size()) + "\n";
    for (std::size_t i = 0; i < v.components.size(); ++i) {
        const auto& c = v.components[i];
        o += "  #" + n(i) + ": " + n(c.quads) + " quads, V-E+F = " + std::to_string(c.euler_characteristic) +
             (c.closed_manifold ? ", closed manifold, genus " + std::to_string(c.genus()) : ", not a closed manifold") +
             ", encloses " + general_number(c.enclosed_volume, 10) + "\n";
    }
    o += "volume: hexes " + general_number(v.hex_volume, 12) + ", enclosed by the boundary " +
         general_number(v.enclosed_volume, 12) + (v.volumes_match() ? " (match)" : " (MISMATCH)") + "\n";
    o += "hexes: " + n(v.inverted_hexes) + " inverted" + ex(v.example_inverted_hexes) + ", " + n(v.degenerate_hexes) +
         " degenerate" + ex(v.example_degenerate_hexes) + ", " + n(v.duplicate_hexes) + " duplicate" +
         ex(v.example_duplicate_hexes) + "\n";
    if (v.ok()) o += "valid\n";
    else o += "INVALID: " + validity_problems(v) + "\n";
    return o;
}

inline std::string validity_problems(const MeshValidity& v) {
    if (v.ok()) return {};
    std::string why;
    auto add = [&](std::size_t count, const char* one, const char* many) {
        if (count == 0) return;
        if (!why.empty()) why += ", ";
        why += std::to_string(count);
        why += ' ';
        why += count == 1 ? one : many;
    };
    if (v.num_hexes == 0) why = "no hexes";
    add(v.overshared_faces, "face shared by 3+ hexes", "faces shared by 3+ hexes");
    add(v.misoriented_interior_faces, "misoriented interior face", "misoriented interior faces");
    add(v.hanging_nodes, "hanging node", "hanging nodes");
    add(v.coincident_vertices, "coincident vertex", "coincident vertices");
    add(v.duplicate_hexes, "duplicate hex", "duplicate hexes");
    add(v.open_boundary_edges, "open boundary edge", "open boundary edges");
    add(v.nonmanifold_boundary_edges, "non-manifold boundary edge", "non-manifold boundary edges");
    add(v.inconsistent_boundary_edges, "inconsistently oriented boundary edge", "inconsistently oriented boundary edges");
    add(v.nonmanifold_boundary_vertices, "non-manifold boundary vertex", "non-manifold boundary vertices");
    add(v.inverted_hexes, "inverted hex", "inverted hexes");
    add(v.degenerate_hexes, "degenerate hex", "degenerate hexes");
    return why;
}

HEXGEN_NAMESPACE_END
