// hexgen/conform/three_refinement.hpp
// The 3-refinement baselines of paper §2.2 / Fig. 6: node-marking 3-refinement templates (Schneiders 1996,
// Ito-Shih-Soni 2009 style), with propagation (ThreeRefinement) or with a pillow layer around the refined
// region (ThreeRefinementPillowed, Fig. 6(d)).
//
//   ConformResult three_refinement(const HexMesh& mesh, std::span<const Index> refine, const ConformOptions& = {});
//   ConformResult three_refinement_pillowed(const HexMesh& mesh, std::span<const Index> refine, const ConformOptions& = {});
//   ConformResult conform_three_refinement(TreeT& tree, std::span<const std::int32_t> refine_once_leaves, opts);
//   ConformResult conform_three_refinement_pillowed(TreeT& tree, std::span<const std::int32_t> leaves, opts);
//   conform<ThreeRefinement>(tree, opts), conform<ThreeRefinementPillowed>(tree, opts)  (empty request)
//
// Input: a conforming hex mesh (positive hexes, shared corner ids; e.g. the leaf mesh of a uniform tree, any
// cell shape) and the cells to refine once (each becomes 27). Output: a conforming all-hex mesh, in the same
// ConformResult / ConformReport as the 2-refinement stage (attributes "level" = 0 for kept and transition
// hexes, 1 for the hexes of a 1:27 split; "transition" = 1 for template hexes; boundary quads computed).
// ThreeRefinement: mark all 8 nodes of each requested hex; a hex whose marked nodes are none, one corner,
// one edge, one face or all gets that template (three_refinement_templates.hpp), any other pattern gets all 8
// nodes marked (propagation, counted in report.balance_splits); iterate to a fixed point. With complete_faces
// (default) a pattern that lies in one face marks just that face's 4 nodes: the literal "all 8" rule makes
// any staircase region (a digital sphere) grow without bound -- a face with 3 marked nodes forces the outside
// cell too -- and filled the whole box in the Fig. 6 setup (79x the elements); face completion stops at the
// region's box hull.
// ThreeRefinementPillowed: no propagation except a closure (outside cells at concave steps, edge or corner
// contacts join the region; counted in report.balance_splits); every node on the boundary of the requested
// region gets a copy (report.pillow_nodes) used by the region's hexes, placed pillow_distance x the way to the
// mean centroid of its region hexes (the region shrinks); a pillow hex joins each boundary quad to its copy, so every transition hex has exactly one
// marked face and gets the face template. (Nodes where the region touches itself only along an edge or a
// corner get one copy; see the notes in the final report of issue 5 for such regions.)
// Template nodes are placed by the trilinear map of their coarse hex; nodes on coarse edges and faces are
// shared through keys (sorted edge ids + position, face min-id corner + its diagonal + position).
#pragma once
#include <algorithm>
#include <chrono>
#include <cmath>
#include <span>
#include <string>
#include <vector>

#include "../core/parallel.hpp"
#include "../quality/scaled_jacobian.hpp"
#include "conform.hpp"
#include "detail/key_map.hpp"
#include "detail/three_refinement_templates.hpp"

HEXGEN_NAMESPACE_BEGIN

namespace detail {

struct ThreeNodeKey {
    Index a = 0, b = 0, c = 0, d = 0;
    bool operator==(const ThreeNodeKey& o) const { return a == o.a && b == o.b && c == o.c && d == o.d; }
};

/// Node marking with propagation: returns the mask of each hex at the fixed point; counts propagated hexes.
/// complete_faces: a non-template pattern lying in one face marks that face (else all 8 nodes).
inline std::vector<std::uint8_t> three_marking(const HexMesh& m, std::span<const Index> refine, bool propagate,
                                               std::int64_t& propagated, int& iterations, int max_iterations,
                                               bool complete_faces = true) {
    const auto& T = ThreePatternTable::get();
    std::vector<std::uint8_t> marked(m.points.size(), 0), full(m.hexes.size(), 0);
    for (Index h : refine) {
        if (h < 0 || h >= m.num_hexes()) throw Error("three_refinement: refine index out of range", ErrorLocation{{}, -1, -1, h});
        full[h] = 1;
        for (Index v : m.hexes[h]) marked[v] = 1;
    }
    std::vector<std::uint8_t> mask(m.hexes.size(), 0);
    propagated = 0;
    iterations = 0;
    for (;;) {
        bool changed = false;
        for (std::size_t h = 0; h < m.hexes.size(); ++h) {
            int k = 0;
            for (int c = 0; c < 8; ++c) k |= marked[m.hexes[h][c]] << c;
            mask[h] = static_cast<std::uint8_t>(k);
            if (T.kind[k] == ThreeTemplateKind::none) {
                if (!propagate) throw Error("three_refinement_pillowed: a hex has a non-template pattern after pillowing", ErrorLocation{{}, -1, -1, static_cast<std::int64_t>(h)});
                // the smallest template pattern containing the marked nodes: one face, else all 8
                int to = 0xFF;
                if (complete_faces)
                    for (const auto& f : hex_topology::faces) {
                        const int fm = 1 << f[0] | 1 << f[1] | 1 << f[2] | 1 << f[3];
                        if ((k & ~fm) == 0) to = fm;
                    }
                for (int c = 0; c < 8; ++c)
                    if (to >> c & 1) marked[m.hexes[h][c]] = 1;
                mask[h] = static_cast<std::uint8_t>(to);
                changed = true;
            }
        }
        if (!changed) break;
        if (++iterations > max_iterations) throw Error("three_refinement: no fixed point of the node marking");
    }
    for (std::size_t h = 0; h < m.hexes.size(); ++h)
        if (mask[h] == 0xFF && !full[h]) ++propagated;
    return mask;
}

/// Applies the templates to every hex by its mask. `level_in` gives each input hex's level (may be empty).
inline HexMesh three_apply_templates(const HexMesh& m, const std::vector<std::uint8_t>& mask, ConformReport& rep) {
    const auto& T = ThreePatternTable::get();
    HexMesh out;
    out.points = m.points;
    std::vector<std::int32_t> level, transition;
    FlatKeyMap<ThreeNodeKey> keys(m.hexes.size() * 4 + 16);
    std::int64_t template_hexes = 0;
    std::vector<Index> id;
    for (std::size_t h = 0; h < m.hexes.size(); ++h) {
        const Hex& H = m.hexes[h];
        const auto kind = T.kind[mask[h]];
        if (kind == ThreeTemplateKind::keep) {
            out.hexes.push_back(H);
            level.push_back(0);
            transition.push_back(0);
            continue;
        }
        HEXGEN_ASSERT(kind != ThreeTemplateKind::none, "three_refinement: every hex has a template pattern");
        const ThreeTemplate& tp = T.templates[static_cast<int>(kind)];
        const CubeSymmetry& S = T.symmetry[mask[h]];
        std::array<Point, 8> P;
        for (int c = 0; c < 8; ++c) P[c] = m.points[H[c]];
        id.assign(tp.nodes.size(), invalid_index);
        for (std::size_t n = 0; n < tp.nodes.size(); ++n) {
            const auto r = S.apply(tp.nodes[n]);
            int on[3], nb = 0;
            for (int a = 0; a < 3; ++a) {
                on[a] = std::abs(r[a]) < 1e-9 ? 0 : std::abs(r[a] - 1) < 1e-9 ? 1 : -1;
                nb += on[a] >= 0;
            }
            auto corner_of = [&](int x, int y, int z) {
                for (int c = 0; c < 8; ++c)
                    if (hex_topology::corner_coords[c][0] == x && hex_topology::corner_coords[c][1] == y && hex_topology::corner_coords[c][2] == z) return c;
                return -1;
            };
            auto fresh = [&] {
                Point p = Point::Zero();
                for (int c = 0; c < 8; ++c) {
                    const auto& cc = hex_topology::corner_coords[c];
                    p += (cc[0] ? r[0] : 1 - r[0]) * (cc[1] ? r[1] : 1 - r[1]) * (cc[2] ? r[2] : 1 - r[2]) * P[c];
                }
                out.points.push_back(p);
                return static_cast<Index>(out.points.size() - 1);
            };
            if (nb == 3) {
                id[n] = H[corner_of(on[0], on[1], on[2])];
            } else if (nb == 2) {
                int free = 0;
                while (on[free] >= 0) ++free;
                int c0[3] = {on[0], on[1], on[2]}, c1[3] = {on[0], on[1], on[2]};
                c0[free] = 0;
                c1[free] = 1;
                Index g0 = H[corner_of(c0[0], c0[1], c0[2])], g1 = H[corner_of(c1[0], c1[1], c1[2])];
                double t = r[free];
                if (g0 > g1) {
                    std::swap(g0, g1);
                    t = 1 - t;
                }
                const ThreeNodeKey key{g0, g1, static_cast<Index>(std::lround(t * 6)), -1};
                Index got = keys.find(key);
                if (got == invalid_index) got = keys.insert(key, fresh());
                id[n] = got;
            } else if (nb == 1) {
                int fa = 0;
                while (on[fa] < 0) ++fa;
                const int u = fa == 0 ? 1 : 0, w = fa == 2 ? 1 : 2;
                // face corners in (u,w) grid
                Index g[2][2];
                for (int i = 0; i < 2; ++i)
                    for (int j = 0; j < 2; ++j) {
                        int cc[3];
                        cc[fa] = on[fa];
                        cc[u] = i;
                        cc[w] = j;
                        g[i][j] = H[corner_of(cc[0], cc[1], cc[2])];
                    }
                int oi = 0, oj = 0;
                for (int i = 0; i < 2; ++i)
                    for (int j = 0; j < 2; ++j)
                        if (g[i][j] < g[oi][oj]) oi = i, oj = j;
                double pu = oi ? 1 - r[u] : r[u], pw = oj ? 1 - r[w] : r[w];
                // u axis towards the smaller of the two neighbours
                if (g[1 - oi][oj] > g[oi][1 - oj]) std::swap(pu, pw);
                const ThreeNodeKey key{g[oi][oj], g[1 - oi][1 - oj], static_cast<Index>(std::lround(pu * 6) * 8 + std::lround(pw * 6)), -2};
                Index got = keys.find(key);
                if (got == invalid_index) got = keys.insert(key, fresh());
                id[n] = got;
            } else {
                id[n] = fresh();
            }
        }
        const std::int32_t lev = kind == ThreeTemplateKind::full ? 1 : 0;
        for (const Hex& th : tp.hexes) {
            Hex o;
            for (int j = 0; j < 8; ++j) o[j] = id[th[S.reflects ? (j + 4) % 8 : j]];
            out.hexes.push_back(o);
            level.push_back(lev);
            transition.push_back(kind == ThreeTemplateKind::full ? 0 : 1);
            template_hexes += kind == ThreeTemplateKind::full ? 0 : 1;
        }
    }
    out.cell_attributes["level"] = std::move(level);
    out.cell_attributes["transition"] = std::move(transition);
    rep.template_hexes = template_hexes;
    return out;
}

inline void three_quality(const HexMesh& mesh, const ConformOptions& opt, ConformReport& rep) {
    rep.hexes_out = mesh.num_hexes();
    rep.vertices_out = mesh.num_points();
    if (opt.compute_quality) fill_quality(mesh, opt, rep);
}

/// Pillow layer around the region `in_region` (one flag per hex): returns the new mesh (region hexes first
/// in their order, then the others, then the pillow hexes) and sets `marked_region` for its hexes.
inline HexMesh three_pillow(const HexMesh& m, const std::vector<std::uint8_t>& in_region, double distance,
                            std::vector<Index>& region_hexes, std::int64_t& copies) {
    const Index np = m.num_points();
    // boundary faces of the region that are shared with an outside hex
    struct FaceRef { std::array<Index, 4> sorted; Index h; int f; };
    std::vector<FaceRef> faces;
    faces.reserve(m.hexes.size() * 6);
    for (Index h = 0; h < m.num_hexes(); ++h)
        for (int f = 0; f < 6; ++f) {
            Quad q = m.face(h, f);
            std::sort(q.begin(), q.end());
            faces.push_back({q, h, f});
        }
    std::sort(faces.begin(), faces.end(), [](const FaceRef& x, const FaceRef& y) { return x.sorted != y.sorted ? x.sorted < y.sorted : x.h < y.h; });
    std::vector<std::pair<Index, int>> bq;  // (region hex, face) on the region boundary
    for (std::size_t i = 0; i + 1 < faces.size(); ++i)
        if (faces[i].sorted == faces[i + 1].sorted) {
            const bool a = in_region[faces[i].h], b = in_region[faces[i + 1].h];
            if (a != b) bq.push_back(a ? std::make_pair(faces[i].h, faces[i].f) : std::make_pair(faces[i + 1].h, faces[i + 1].f));
            ++i;
        }
    std::vector<Index> copy(np, invalid_index);
    HexMesh out;
    out.points = m.points;
    for (const auto& [h, f] : bq)
        for (Index v : m.face(h, f))
            if (copy[v] == invalid_index) {
                copy[v] = static_cast<Index>(out.points.size());
                out.points.push_back(m.points[v]);
            }
    copies = static_cast<std::int64_t>(out.points.size()) - np;
    // copy positions: towards the mean centroid of the region hexes at the node (the region side is one
    // piece at every node after the closure, the outside may not be: thin gaps); box planes kept
    Box domain = m.bounding_box();
    std::vector<Point> acc(static_cast<std::size_t>(copies), Point::Zero());
    std::vector<int> cnt(static_cast<std::size_t>(copies), 0);
    for (Index h = 0; h < m.num_hexes(); ++h) {
        if (!in_region[h]) continue;
        Point c = Point::Zero();
        for (Index v : m.hexes[h]) c += m.points[v];
        c /= 8.0;
        for (Index v : m.hexes[h])
            if (copy[v] != invalid_index) {
                acc[copy[v] - np] += c - m.points[v];
                ++cnt[copy[v] - np];
            }
    }
    for (Index v = 0; v < np; ++v) {
        if (copy[v] == invalid_index) continue;
        const Index k = copy[v] - np;
        if (!cnt[k]) continue;
        Vec3 d = distance * acc[k] / cnt[k];
        for (int a = 0; a < 3; ++a)
            if (m.points[v][a] == domain.lo[a] || m.points[v][a] == domain.hi[a]) d[a] = 0;
        out.points[copy[v]] = m.points[v] + d;
    }
    region_hexes.clear();
    for (Index h = 0; h < m.num_hexes(); ++h) {
        Hex H = m.hexes[h];
        if (in_region[h]) {
            region_hexes.push_back(h);
            for (Index& v : H)
                if (copy[v] != invalid_index) v = copy[v];
        }
        out.hexes.push_back(H);
    }
    for (const auto& [h, f] : bq) {
        const Quad q = m.face(h, f);  // outward of the region: the pillow's bottom is its copy, its top the face
        out.hexes.push_back({copy[q[0]], copy[q[1]], copy[q[2]], copy[q[3]], q[0], q[1], q[2], q[3]});
    }
    return out;
}

}  // namespace detail

/// Node-marking 3-refinement with propagation of the cells `refine` of a conforming hex mesh.
inline ConformResult three_refinement(const HexMesh& mesh, std::span<const Index> refine, const ConformOptions& opt = {},
                                      bool complete_faces = true) {
    const auto t_all = std::chrono::steady_clock::now();
    ConformResult r;
    ConformReport& rep = r.report;
    rep.policy = "three_refinement";
    rep.requested_splits = static_cast<std::int64_t>(refine.size());
    auto t0 = std::chrono::steady_clock::now();
    const auto mask = detail::three_marking(mesh, refine, true, rep.balance_splits, rep.iterations, opt.max_iterations, complete_faces);
    rep.time_prepare_s = detail::seconds_since(t0);
    t0 = std::chrono::steady_clock::now();
    r.mesh = detail::three_apply_templates(mesh, mask, rep);
    compute_boundary(r.mesh);
    rep.time_templates_s = detail::seconds_since(t0);
    for (auto k : mask) rep.leaves += k == 0xFF ? 27 : 1;
    detail::three_quality(r.mesh, opt, rep);
    rep.time_total_s = detail::seconds_since(t_all);
    return r;
}

/// 3-refinement with a pillow layer around the requested region (no propagation).
inline ConformResult three_refinement_pillowed(const HexMesh& mesh, std::span<const Index> refine, const ConformOptions& opt = {}) {
    const auto t_all = std::chrono::steady_clock::now();
    ConformResult r;
    ConformReport& rep = r.report;
    rep.policy = "three_refinement_pillowed";
    rep.requested_splits = static_cast<std::int64_t>(refine.size());
    std::vector<std::uint8_t> in(mesh.hexes.size(), 0);
    for (Index h : refine) {
        if (h < 0 || h >= mesh.num_hexes()) throw Error("three_refinement_pillowed: refine index out of range", ErrorLocation{{}, -1, -1, h});
        in[h] = 1;
    }
    auto t0 = std::chrono::steady_clock::now();
    // closure: an outside cell whose region-node pattern is neither a template nor inside one face (a
    // concave step, an edge or corner contact) joins the region, so the region boundary can be pillowed
    {
        const auto& T = detail::ThreePatternTable::get();
        std::vector<std::uint8_t> mk(mesh.points.size(), 0);
        for (std::size_t h = 0; h < in.size(); ++h)
            if (in[h])
                for (Index v : mesh.hexes[h]) mk[v] = 1;
        for (bool changed = true; changed;) {
            changed = false;
            for (std::size_t h = 0; h < in.size(); ++h) {
                if (in[h]) continue;
                int k = 0;
                for (int c = 0; c < 8; ++c) k |= mk[mesh.hexes[h][c]] << c;
                if (T.kind[k] != detail::ThreeTemplateKind::none) continue;
                bool in_face = false;
                for (const auto& f : hex_topology::faces)
                    in_face = in_face || (k & ~(1 << f[0] | 1 << f[1] | 1 << f[2] | 1 << f[3])) == 0;
                if (in_face) continue;
                in[h] = 1;
                ++rep.balance_splits;
                for (Index v : mesh.hexes[h]) mk[v] = 1;
                changed = true;
            }
        }
    }
    std::vector<Index> region;
    HexMesh pillowed = detail::three_pillow(mesh, in, opt.pillow_distance, region, rep.pillow_nodes);
    rep.time_pillow_s = detail::seconds_since(t0);
    t0 = std::chrono::steady_clock::now();
    std::int64_t none = 0;
    const auto mask = detail::three_marking(pillowed, region, false, none, rep.iterations, opt.max_iterations);
    rep.time_prepare_s = detail::seconds_since(t0);
    t0 = std::chrono::steady_clock::now();
    r.mesh = detail::three_apply_templates(pillowed, mask, rep);
    compute_boundary(r.mesh);
    rep.time_templates_s = detail::seconds_since(t0);
    for (auto k : mask) rep.leaves += k == 0xFF ? 27 : 1;
    detail::three_quality(r.mesh, opt, rep);
    rep.time_total_s = detail::seconds_since(t_all);
    return r;
}

namespace detail {
/// The leaf mesh of a tree as a conforming HexMesh, and the leaf indices of the given tree handles.
template <class TreeT>
HexMesh three_leaf_hexmesh(const TreeT& tree, std::span<const std::int32_t> handles, std::vector<Index>& cells) {
    const LeafMesh lm = tree.leaf_mesh();
    for (std::size_t c = 1; c < lm.level.size(); ++c)
        if (lm.level[c] != lm.level[0]) throw Error("three_refinement: the tree's leaves must be conforming (all at one level)");
    HexMesh m;
    m.points = lm.points;
    m.hexes = lm.hexes;
    std::vector<Index> of_handle;
    for (Index c = 0; c < lm.num_leaves(); ++c) {
        const auto hd = static_cast<std::size_t>(lm.leaf[c]);
        if (hd >= of_handle.size()) of_handle.resize(hd + 1, invalid_index);
        of_handle[hd] = c;
    }
    cells.clear();
    for (std::int32_t hd : handles) {
        if (hd < 0 || static_cast<std::size_t>(hd) >= of_handle.size() || of_handle[hd] == invalid_index)
            throw Error("three_refinement: handle is not a leaf", ErrorLocation{{}, -1, -1, hd});
        cells.push_back(of_handle[hd]);
    }
    return m;
}
}  // namespace detail

template <class TreeT>
ConformResult conform_three_refinement(const TreeT& tree, std::span<const std::int32_t> refine_once, const ConformOptions& opt = {},
                                       bool complete_faces = true) {
    std::vector<Index> cells;
    const HexMesh m = detail::three_leaf_hexmesh(tree, refine_once, cells);
    return three_refinement(m, cells, opt, complete_faces);
}
template <class TreeT>
ConformResult conform_three_refinement_pillowed(const TreeT& tree, std::span<const std::int32_t> refine_once, const ConformOptions& opt = {}) {
    std::vector<Index> cells;
    const HexMesh m = detail::three_leaf_hexmesh(tree, refine_once, cells);
    return three_refinement_pillowed(m, cells, opt);
}

/// Policies for conform<P>(tree, options): the tree's (conforming) leaves with an empty request; use the
/// functions above to pass the cells to refine.
struct ThreeRefinement {
    static constexpr const char* name = "three_refinement";
    template <class TreeT>
    static HexMesh run(TreeT& tree, const ConformOptions& opt, ConformReport& rep) {
        ConformResult r = conform_three_refinement(tree, {}, opt);
        rep = r.report;
        return std::move(r.mesh);
    }
};
struct ThreeRefinementPillowed {
    static constexpr const char* name = "three_refinement_pillowed";
    template <class TreeT>
    static HexMesh run(TreeT& tree, const ConformOptions& opt, ConformReport& rep) {
        ConformResult r = conform_three_refinement_pillowed(tree, {}, opt);
        rep = r.report;
        return std::move(r.mesh);
    }
};

HEXGEN_NAMESPACE_END
