// hexgen/conform/three_refinement.hpp
// The 3-refinement baselines of paper §2.2 / Fig. 6: node-marking 3-refinement templates (Schneiders 1996,
// Ito-Shih-Soni 2009 style), with propagation (ThreeRefinement) or with a pillow layer around the refined
// region (ThreeRefinementPillowed, Fig. 6(d)).
//
//   ConformResult three_refinement(const HexMesh& mesh, std::span<const Index> refine, const ConformOptions& = {});
//   ConformResult three_refinement_pillowed(const HexMesh& mesh, std::span<const Index> refine, const ConformOptions& = {});
//   ConformResult conform_three_refinement(TreeT& tree, std::span<const std::int32_t> refine_once_leaves, opts);
//   ConformResult conform_three_refinement_pillowed(TreeT& tree, std::span<const std::int32_t> leaves, opts);
//   ConformResult three_refinement_octree(const LeafMesh& leaves, opts)  multi-level, from the octree's sizes
//   conform<ThreeRefinement>(tree, opts)          = three_refinement_octree(tree.leaf_mesh(), opts)
//   conform<ThreeRefinementPillowed>(tree, opts)  (conforming leaves only, empty request)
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
// ThreeRefinementPillowed: no propagation except a closure that makes the region boundary a 2-manifold (at
// every node the region hexes and the outside hexes are each face-connected; edge and corner contacts and
// pinched cells join the region; concave steps stay outside) -- counted in report.balance_splits; every node
// on the boundary of the region gets a copy (report.pillow_nodes) used by the region's hexes, placed on the
// offset of the region boundary by pillow_distance/2 x the face size (least squares over the inward normals
// of its boundary faces); a pillow hex joins each boundary quad to its copy, so every transition hex has
// exactly one marked face and gets the face template. Where a pillowed or template hex comes out with a
// scaled Jacobian <= 0.05 (saddle nodes of the boundary have no offset that suits all their faces), the
// outside hexes at its copied nodes join the region and the pillow is redone.
// three_refinement_octree(LeafMesh): the multi-level 3-refinement of a vertex-balanced octree (any levels),
// used by the ThreeRefinement policy in the pipeline; see its comment.
// Template nodes are placed by the trilinear map of their coarse hex; nodes on coarse edges and faces are
// shared through keys (sorted edge ids + position, face min-id corner + its diagonal + position).
#pragma once
#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "../core/parallel.hpp"
#include "../quality/scaled_jacobian.hpp"
#include "../tree/leaf_mesh.hpp"
#include <Eigen/Cholesky>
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
        if (max_iterations <= 0) ++iterations;
        if (max_iterations > 0 && ++iterations > max_iterations) throw Error("three_refinement: no fixed point of the node marking");
    }
    for (std::size_t h = 0; h < m.hexes.size(); ++h)
        if (mask[h] == 0xFF && !full[h]) ++propagated;
    return mask;
}

/// Applies the templates to every hex by its mask. `level_in` gives each input hex's level (may be empty).
inline HexMesh three_apply_templates(const HexMesh& m, const std::vector<std::uint8_t>& mask, ConformReport& rep,
                                     std::vector<Index>* source = nullptr) {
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
            if (source) source->push_back(static_cast<Index>(h));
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
            if (source) source->push_back(static_cast<Index>(h));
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

/// The common end of both 3-refinements: the templates on mesh by mask, the boundary, the leaf count, the
/// quality and the template / total times in r.report.
inline void three_finish(ConformResult& r, const HexMesh& mesh, const std::vector<std::uint8_t>& mask,
                         const ConformOptions& opt, std::chrono::steady_clock::time_point t_all) {
    ConformReport& rep = r.report;
    const auto t0 = std::chrono::steady_clock::now();
    r.mesh = three_apply_templates(mesh, mask, rep);
    compute_boundary(r.mesh);
    rep.time_templates_s = seconds_since(t0);
    for (auto k : mask) rep.leaves += k == 0xFF ? 27 : 1;
    three_quality(r.mesh, opt, rep);
    rep.time_total_s = seconds_since(t_all);
}
/// Closure before pillowing: the region boundary must be a 2-manifold, so at every node both the region
/// hexes and the outside hexes around it must be face-connected (through faces at the node). Where the
/// region is in several pieces at a node (edge or corner contacts) every outside hex at the node joins;
/// where the outside is, every outside piece but the largest joins. Repeated to a fixed point; returns the
/// number of hexes added. Concave steps stay outside: the pillow layer handles them.
inline std::int64_t three_pillow_closure(const HexMesh& m, std::vector<std::uint8_t>& in) {
    const Index np = m.num_points();
    std::vector<Index> start(static_cast<std::size_t>(np) + 1, 0), inc;
    for (const Hex& H : m.hexes)
        for (Index v : H) ++start[v + 1];
    for (Index v = 0; v < np; ++v) start[v + 1] += start[v];
    inc.resize(static_cast<std::size_t>(start[np]));
    {
        std::vector<Index> fill(start.begin(), start.end() - 1);
        for (Index h = 0; h < m.num_hexes(); ++h)
            for (Index v : m.hexes[h]) inc[fill[v]++] = h;
    }
    auto share_face = [&](Index a, Index b) {
        int common = 0;
        for (Index x : m.hexes[a])
            for (Index y : m.hexes[b]) common += x == y;
        return common >= 4;
    };
    std::int64_t added = 0;
    std::vector<Index> around, comp;
    for (bool changed = true; changed;) {
        changed = false;
        for (Index v = 0; v < np; ++v) {
            around.assign(inc.begin() + start[v], inc.begin() + start[v + 1]);
            int nin = 0;
            for (Index h : around) nin += in[h] != 0;
            if (nin == 0 || nin == static_cast<int>(around.size())) continue;
            // face-connected components of each side among the hexes around v
            comp.assign(around.size(), -1);
            int ncomp = 0;
            std::vector<int> side_count(2, 0), size;
            for (std::size_t i = 0; i < around.size(); ++i) {
                if (comp[i] >= 0) continue;
                const bool side = in[around[i]] != 0;
                ++side_count[side];
                size.push_back(0);
                std::vector<std::size_t> stack{i};
                comp[i] = ncomp;
                while (!stack.empty()) {
                    const std::size_t a = stack.back();
                    stack.pop_back();
                    ++size[ncomp];
                    for (std::size_t j = 0; j < around.size(); ++j)
                        if (comp[j] < 0 && (in[around[j]] != 0) == side && share_face(around[a], around[j])) {
                            comp[j] = ncomp;
                            stack.push_back(j);
                        }
                }
                ++ncomp;
            }
            if (side_count[1] > 1) {
                for (Index h : around)
                    if (!in[h]) {
                        in[h] = 1;
                        ++added;
                    }
                changed = true;
            } else if (side_count[0] > 1) {
                int keep = -1;
                for (std::size_t i = 0; i < around.size(); ++i)
                    if (!in[around[i]] && (keep < 0 || size[comp[i]] > size[keep])) keep = comp[i];
                for (std::size_t i = 0; i < around.size(); ++i)
                    if (!in[around[i]] && comp[i] != keep) {
                        in[around[i]] = 1;
                        ++added;
                    }
                changed = true;
            }
        }
    }
    return added;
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
    // copy positions: the pillow layer is an offset of the region boundary by distance/2 x the face size:
    // the copy solves x . n_i = delta_i (least squares, slightly damped) over the boundary faces at the node
    // (n_i the inward unit normal): a flat face moves along its normal, a convex edge or corner along the
    // sum of its normals, a concave corner as far as its offset planes meet. Box planes are kept.
    Box domain = m.bounding_box();
    std::vector<Eigen::Matrix3d> A(static_cast<std::size_t>(copies), Eigen::Matrix3d::Zero());
    std::vector<Vec3> b(static_cast<std::size_t>(copies), Vec3::Zero());
    std::vector<int> cnt(static_cast<std::size_t>(copies), 0);
    for (const auto& [h, f] : bq) {
        const Quad q = m.face(h, f);
        const Vec3 area = 0.5 * (m.points[q[2]] - m.points[q[0]]).cross(m.points[q[3]] - m.points[q[1]]);
        const double len = area.norm();
        if (!(len > 0)) continue;
        const Vec3 n = -area / len;  // into the region
        const double delta = 0.5 * distance * std::sqrt(len);
        for (Index v : q) {
            const Index k = copy[v] - np;
            A[k] += n * n.transpose();
            b[k] += delta * n;
            ++cnt[k];
        }
    }
    for (Index v = 0; v < np; ++v) {
        if (copy[v] == invalid_index) continue;
        const Index k = copy[v] - np;
        if (!cnt[k]) continue;
        const Eigen::Matrix3d M = A[k] + 1e-3 * cnt[k] * Eigen::Matrix3d::Identity();
        Vec3 d = M.ldlt().solve(b[k]);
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
    detail::three_finish(r, mesh, mask, opt, t_all);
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
    // closure, pillow, templates; where a pillowed or template hex comes out with a scaled Jacobian below
    // min_quality (saddle nodes of the region boundary have no inward offset that suits all their faces),
    // the outside hexes at its copied nodes join the region and the round is repeated
    constexpr double min_quality = 0.05;
    const Index np = mesh.num_points();
    std::vector<Index> region, source;
    std::vector<std::uint8_t> mask;
    HexMesh pillowed;
    rep.balance_splits = 0;
    for (int round = 0;; ++round) {
        rep.balance_splits += detail::three_pillow_closure(mesh, in);
        pillowed = detail::three_pillow(mesh, in, opt.pillow_distance, region, rep.pillow_nodes);
        std::int64_t none = 0;
        mask = detail::three_marking(pillowed, region, false, none, rep.iterations, opt.max_iterations);
        source.clear();
        ConformReport scratch;
        r.mesh = detail::three_apply_templates(pillowed, mask, scratch, &source);
        std::vector<std::uint8_t> bad_coarse(pillowed.hexes.size(), 0);
        std::vector<double> q(r.mesh.hexes.size());
        parallel_for(q.size(), opt.threads, [&](std::size_t i) { q[i] = scaled_jacobian(r.mesh.corners(static_cast<Index>(i))); });
        bool any = false;
        for (std::size_t i = 0; i < q.size(); ++i)
            if (!(q[i] > min_quality)) bad_coarse[source[i]] = 1, any = true;
        if (!any) break;
        if (opt.max_iterations > 0 && round >= opt.max_iterations) throw Error("three_refinement_pillowed: poor pillow hexes remain after growing the region");
        // the original node of each copy: copies follow the originals in point order
        std::vector<std::uint8_t> grow(static_cast<std::size_t>(np), 0);
        std::vector<Index> original(pillowed.points.size() - static_cast<std::size_t>(np), invalid_index);
        for (Index h = 0; h < mesh.num_hexes(); ++h)
            if (in[h])
                for (int c = 0; c < 8; ++c)
                    if (pillowed.hexes[h][c] >= np) original[pillowed.hexes[h][c] - np] = mesh.hexes[h][c];
        for (std::size_t h = 0; h < pillowed.hexes.size(); ++h)
            if (bad_coarse[h])
                for (Index v : pillowed.hexes[h])
                    if (v >= np && original[v - np] != invalid_index) grow[original[v - np]] = 1;
        std::int64_t grown = 0;
        for (Index h = 0; h < mesh.num_hexes(); ++h) {
            if (in[h]) continue;
            bool g = false;
            for (Index v : mesh.hexes[h]) g = g || grow[v];
            if (g) in[h] = 1, ++grown;
        }
        if (grown == 0) throw Error("three_refinement_pillowed: poor pillow hexes that growing the region does not remove");
        rep.balance_splits += grown;
    }
    rep.time_pillow_s = detail::seconds_since(t0);
    detail::three_finish(r, pillowed, mask, opt, t_all);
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

namespace detail {

/// Exact integer triple (cell index or lattice node) used as a hash key.
struct ThreeKey3 {
    std::int64_t x = 0, y = 0, z = 0;
    bool operator==(const ThreeKey3& o) const { return x == o.x && y == o.y && z == o.z; }
};

/// A set of ThreeKey3 that remembers its insertion order (deterministic iteration).
struct ThreeKeySet {
    FlatKeyMap<ThreeKey3> map{64};
    std::vector<ThreeKey3> list;
    bool contains(const ThreeKey3& k) const { return map.find(k) != invalid_index; }
    bool insert(const ThreeKey3& k) {
        if (contains(k)) return false;
        map.insert(k, static_cast<Index>(list.size()));
        list.push_back(k);
        return true;
    }
    std::size_t size() const { return list.size(); }
};

inline std::int64_t three_pow3(int d) {
    std::int64_t p = 1;
    for (int i = 0; i < d; ++i) p *= 3;
    return p;
}
inline std::int64_t three_floor_div(std::int64_t a, std::int64_t b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

/// The 3-adic tree built from a vertex-balanced octree's leaves (see three_refinement_octree).
struct ThreeAdicTree {
    int base_level = 0;                 ///< octree level of the base cells (depth 0)
    int depth = 0;                      ///< D: the finest 3-adic depth
    std::int64_t base_size = 1;         ///< base cell edge in octree key units
    GridKey key_min{};                  ///< smallest octree key (base cell index 0)
    ThreeKeySet base;                   ///< base cells (depth-0 indices)
    std::vector<ThreeKeySet> refined;   ///< refined[d]: depth-d cells split into 27 (d < depth)
    std::vector<ThreeKeySet> extra;     ///< extra[d]: depth-d nodes marked by face completion
    std::vector<ThreeKeySet> marks;     ///< marks[d]: corners of refined[d] plus extra[d]

    bool in_domain(const ThreeKey3& c, int d) const {
        const std::int64_t p = three_pow3(d);
        return base.contains({three_floor_div(c.x, p), three_floor_div(c.y, p), three_floor_div(c.z, p)});
    }
    /// depth-d cell c is a leaf of the 3-adic tree
    bool is_leaf(const ThreeKey3& c, int d) const {
        if (d < depth && refined[d].contains(c)) return false;
        if (d == 0) return base.contains(c);
        return refined[d - 1].contains({three_floor_div(c.x, 3), three_floor_div(c.y, 3), three_floor_div(c.z, 3)});
    }
    bool refine(const ThreeKey3& c, int d) {
        if (!refined[d].insert(c)) return false;
        for (int k = 0; k < 8; ++k) {
            const auto& cc = hex_topology::corner_coords[k];
            marks[d].insert({c.x + cc[0], c.y + cc[1], c.z + cc[2]});
        }
        return true;
    }
    int mask(const ThreeKey3& c, int d) const {
        if (d >= depth) return 0;
        int k = 0;
        for (int i = 0; i < 8; ++i) {
            const auto& cc = hex_topology::corner_coords[i];
            k |= static_cast<int>(marks[d].contains({c.x + cc[0], c.y + cc[1], c.z + cc[2]})) << i;
        }
        return k;
    }
    /// Vertex balance: the 27 depth-d neighbours of every refined depth-d cell exist (their parents are refined).
    bool balance() {
        bool changed = false;
        for (int d = depth - 1; d >= 1; --d)
            for (std::size_t i = 0; i < refined[d].list.size(); ++i) {
                const ThreeKey3 c = refined[d].list[i];
                for (int dz = -1; dz <= 1; ++dz)
                    for (int dy = -1; dy <= 1; ++dy)
                        for (int dx = -1; dx <= 1; ++dx) {
                            const ThreeKey3 n{c.x + dx, c.y + dy, c.z + dz};
                            if (!in_domain(n, d)) continue;
                            changed |= refine({three_floor_div(n.x, 3), three_floor_div(n.y, 3), three_floor_div(n.z, 3)}, d - 1);
                        }
            }
        return changed;
    }
    /// The leaves at depth d, in a deterministic order.
    std::vector<ThreeKey3> leaves(int d) const {
        std::vector<ThreeKey3> out;
        if (d == 0) {
            for (const auto& c : base.list)
                if (is_leaf(c, 0)) out.push_back(c);
            return out;
        }
        for (const auto& p : refined[d - 1].list)
            for (int k = 0; k < 27; ++k) {
                const ThreeKey3 c{p.x * 3 + k % 3, p.y * 3 + k / 3 % 3, p.z * 3 + k / 9};
                if (d >= depth || !refined[d].contains(c)) out.push_back(c);
            }
        return out;
    }
    /// Face completion may mark depth-d node n: every depth-d cell around n is a depth-d leaf.
    bool may_mark(const ThreeKey3& n, int d) const {
        for (int k = 0; k < 8; ++k) {
            const auto& cc = hex_topology::corner_coords[k];
            const ThreeKey3 c{n.x - cc[0], n.y - cc[1], n.z - cc[2]};
            if (!in_domain(c, d)) continue;
            if (!is_leaf(c, d)) return false;
        }
        return true;
    }
};

}  // namespace detail

/// Node-marking 3-refinement of a vertex-balanced octree (LeafMesh of a Tree<CubeCell>, any levels).
/// The octree's sizes are turned into a 3-adic tree over the cells of a base level (each 3-adic split makes
/// 27 cells of a third of the edge): a base cell is refined to the depth whose edge is at most the edge of
/// every octree leaf it overlaps (so the mesh is at least as fine as the octree everywhere). The base level
/// is the octree level <= the coarsest leaf level minimising 3^D / 2^(finest - base) (the over-refinement of
/// the finest cells). The 3-adic tree is vertex balanced, then every leaf marks the corners it shares with
/// a finer leaf; a leaf whose marks are not a template pattern (none, corner, edge, face) is refined, or,
/// when the marks lie in one face and every cell around the missing face nodes is a leaf of the same depth,
/// that face is completed (extra marks, no refinement); repeated to a fixed point (report.balance_splits:
/// 3-adic cells split beyond the size request; report.requested_splits: the cells the request splits).
/// Output: conforming hexes that fill the octree's leaves exactly; attributes "level" (the octree level of
/// the same edge, rounded) and "transition". Throws if the leaves are not axis-aligned cubes (RD tree).
inline ConformResult three_refinement_octree(const LeafMesh& lm, const ConformOptions& opt = {}, bool complete_faces = true) {
    const auto t_all = std::chrono::steady_clock::now();
    ConformResult r;
    ConformReport& rep = r.report;
    rep.policy = "three_refinement";
    if (lm.num_leaves() == 0) return r;
    auto t0 = std::chrono::steady_clock::now();
    detail::ThreeAdicTree T;
    int lmin = 127, lmax = 0;
    GridKey kmin{INT64_MAX, INT64_MAX, INT64_MAX};
    for (const auto& k : lm.keys)
        for (int a = 0; a < 3; ++a) kmin[a] = std::min(kmin[a], k[a]);
    std::vector<GridKey> lo(lm.hexes.size());
    for (Index c = 0; c < lm.num_leaves(); ++c) {
        lmin = std::min<int>(lmin, lm.level[c]);
        lmax = std::max<int>(lmax, lm.level[c]);
        const std::int64_t w = std::int64_t{1} << (lm.max_level - lm.level[c]);
        const GridKey& k0 = lm.keys[lm.hexes[c][0]];
        for (int v = 0; v < 8; ++v) {
            const auto& cc = hex_topology::corner_coords[v];
            const GridKey& k = lm.keys[lm.hexes[c][v]];
            for (int a = 0; a < 3; ++a)
                if (k[a] != k0[a] + cc[a] * w) throw Error("three_refinement: the tree's leaves must be axis-aligned cubes (octree)", ErrorLocation{{}, -1, -1, c});
        }
        for (int a = 0; a < 3; ++a) lo[c][a] = k0[a] - kmin[a];
    }
    // base level: smallest over-refinement 3^D / 2^m of the finest cells (ties: the finer base)
    auto depth_for = [](int m) {
        int d = 0;
        while (detail::three_pow3(d) < (std::int64_t{1} << m)) ++d;
        return d;
    };
    double best = 1e300;
    for (int lb = lmin; lb >= 0; --lb) {
        const int m = lmax - lb;
        const double ratio = static_cast<double>(detail::three_pow3(depth_for(m))) / static_cast<double>(std::int64_t{1} << m);
        if (ratio < best - 1e-9) {
            best = ratio;
            T.base_level = lb;
        }
    }
    T.depth = depth_for(lmax - T.base_level);
    T.base_size = std::int64_t{1} << (lm.max_level - T.base_level);
    T.key_min = kmin;
    T.refined.resize(T.depth);
    T.extra.resize(T.depth);
    T.marks.resize(T.depth);
    const std::int64_t S = T.base_size;
    for (Index c = 0; c < lm.num_leaves(); ++c) T.base.insert({lo[c][0] / S, lo[c][1] / S, lo[c][2] / S});
    // the size request: depth-d cells larger than an octree leaf they overlap are split
    for (Index c = 0; c < lm.num_leaves(); ++c) {
        const int t = depth_for(lm.level[c] - T.base_level);
        const std::int64_t w = std::int64_t{1} << (lm.max_level - lm.level[c]);
        for (int d = 0; d < t; ++d) {
            const std::int64_t p = detail::three_pow3(d);
            std::int64_t i0[3], i1[3];
            for (int a = 0; a < 3; ++a) {
                i0[a] = detail::three_floor_div(lo[c][a] * p, S);
                i1[a] = detail::three_floor_div((lo[c][a] + w) * p + S - 1, S) - 1;
            }
            for (std::int64_t z = i0[2]; z <= i1[2]; ++z)
                for (std::int64_t y = i0[1]; y <= i1[1]; ++y)
                    for (std::int64_t x = i0[0]; x <= i1[0]; ++x) T.refine({x, y, z}, d);
        }
    }
    for (int d = 0; d < T.depth; ++d) rep.requested_splits += static_cast<std::int64_t>(T.refined[d].size());
    // balance and node-marking propagation to a fixed point
    const auto& PT = detail::ThreePatternTable::get();
    for (;;) {
        T.balance();
        bool changed = false;
        for (int d = 0; d < T.depth; ++d) {
            for (const auto& c : T.leaves(d)) {
                if (T.refined[d].contains(c)) continue;
                const int k = T.mask(c, d);
                const auto kind = PT.kind[k];
                if (kind != detail::ThreeTemplateKind::none && kind != detail::ThreeTemplateKind::full) continue;
                bool done = false;
                if (complete_faces && kind == detail::ThreeTemplateKind::none) {
                    for (const auto& f : hex_topology::faces) {
                        const int fm = 1 << f[0] | 1 << f[1] | 1 << f[2] | 1 << f[3];
                        if ((k & ~fm) != 0) continue;
                        bool ok = true;
                        for (int v : f) {
                            const auto& cc = hex_topology::corner_coords[v];
                            const detail::ThreeKey3 n{c.x + cc[0], c.y + cc[1], c.z + cc[2]};
                            if (!(k >> v & 1) && !T.may_mark(n, d)) ok = false;
                        }
                        if (!ok) break;
                        for (int v : f) {
                            const auto& cc = hex_topology::corner_coords[v];
                            const detail::ThreeKey3 n{c.x + cc[0], c.y + cc[1], c.z + cc[2]};
                            T.extra[d].insert(n);
                            T.marks[d].insert(n);
                        }
                        done = true;
                        break;
                    }
                }
                if (!done) T.refine(c, d);
                changed = true;
            }
        }
        if (!changed) break;
        if (++rep.iterations > 100000 || (opt.max_iterations > 0 && rep.iterations > opt.max_iterations)) throw Error("three_refinement: no fixed point of the node marking");
    }
    std::int64_t total = 0;
    for (int d = 0; d < T.depth; ++d) total += static_cast<std::int64_t>(T.refined[d].size());
    rep.balance_splits = total - rep.requested_splits;
    rep.time_prepare_s = detail::seconds_since(t0);
    // templates on every leaf; nodes shared through their exact lattice coordinates (units of S / (6 3^D))
    t0 = std::chrono::steady_clock::now();
    HexMesh& out = r.mesh;
    detail::FlatKeyMap<detail::ThreeKey3> node_id(lm.hexes.size() * 8 + 64);
    std::vector<std::int32_t> level, transition;
    const std::int64_t den = 6 * detail::three_pow3(T.depth);
    const double lattice_den = static_cast<double>(den);
    std::vector<Index> id;
    for (int d = 0; d <= T.depth; ++d) {
        const std::int64_t scale = detail::three_pow3(T.depth - d);
        const std::int32_t oct_level = T.base_level + static_cast<std::int32_t>(std::lround(d * std::log2(3.0)));
        for (const auto& c : T.leaves(d)) {
            const int k = T.mask(c, d);
            const auto kind = PT.kind[k];
            HEXGEN_ASSERT(kind != detail::ThreeTemplateKind::none && kind != detail::ThreeTemplateKind::full, "three_refinement: every leaf has a template pattern");
            auto node = [&](const std::array<double, 3>& ref) {
                const detail::ThreeKey3 L{(c.x * 6 + std::llround(ref[0] * 6)) * scale, (c.y * 6 + std::llround(ref[1] * 6)) * scale,
                                          (c.z * 6 + std::llround(ref[2] * 6)) * scale};
                Index got = node_id.find(L);
                if (got == invalid_index) {
                    got = static_cast<Index>(out.points.size());
                    node_id.insert(L, got);
                    // key-space coordinate L S / (6 3^D): one correctly rounded division (exact on the octree's own lattice)
                    const Point key(static_cast<double>(L.x * S + kmin[0] * den) / lattice_den,
                                    static_cast<double>(L.y * S + kmin[1] * den) / lattice_den,
                                    static_cast<double>(L.z * S + kmin[2] * den) / lattice_den);
                    out.points.push_back(lm.origin + lm.unit * key);
                }
                return got;
            };
            if (kind == detail::ThreeTemplateKind::keep) {
                Hex h;
                for (int v = 0; v < 8; ++v) {
                    const auto& cc = hex_topology::corner_coords[v];
                    h[v] = node({double(cc[0]), double(cc[1]), double(cc[2])});
                }
                out.hexes.push_back(h);
                level.push_back(oct_level);
                transition.push_back(0);
                continue;
            }
            const detail::ThreeTemplate& tp = PT.templates[static_cast<int>(kind)];
            const detail::CubeSymmetry& sym = PT.symmetry[k];
            id.assign(tp.nodes.size(), invalid_index);
            for (std::size_t n = 0; n < tp.nodes.size(); ++n) id[n] = node(sym.apply(tp.nodes[n]));
            for (const Hex& th : tp.hexes) {
                Hex o;
                for (int j = 0; j < 8; ++j) o[j] = id[th[sym.reflects ? (j + 4) % 8 : j]];
                out.hexes.push_back(o);
                level.push_back(oct_level);
                transition.push_back(1);
                ++rep.template_hexes;
            }
        }
    }
    rep.leaves = 0;
    for (int d = 0; d <= T.depth; ++d) rep.leaves += static_cast<std::int64_t>(T.leaves(d).size());
    out.cell_attributes["level"] = std::move(level);
    out.cell_attributes["transition"] = std::move(transition);
    compute_boundary(out);
    rep.time_templates_s = detail::seconds_since(t0);
    detail::three_quality(out, opt, rep);
    rep.time_total_s = detail::seconds_since(t_all);
    return r;
}

/// Policies for conform<P>(tree, options): the tree's (conforming) leaves with an empty request; use the
/// functions above to pass the cells to refine.
struct ThreeRefinement {
    static constexpr const char* name = "three_refinement";
    template <class TreeT>
    static HexMesh run(TreeT& tree, const ConformOptions& opt, ConformReport& rep) {
        ConformResult r = three_refinement_octree(tree.leaf_mesh(), opt);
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
