// hexgen/conform/two_refinement_generic.hpp
// The 2-refinement conform step for any tree of affine parallelepiped cells (the RD tree: rhombohedral roots
// meeting at irregular vertices, valence != 8), decided topologically on exact keys and geometrically on the
// real positions. The octree (axis-cube) path of two_refinement.hpp is kept as it is; TwoRefinement::run
// dispatches here when the leaves are not axis-aligned cubes.
//
// Input: a LeafMesh (exact integer keys, every cell an affine parallelepiped split at midpoints, children in
// the parent's corner order), ConformOptions.
// Output of build_generic_two_refinement(): either the conforming mesh, or the list of leaves that must be split
// (with their siblings) before it can be built. Rules, per level i (coarse i, fine i + 1):
//   sibling rule    a leaf whose parent has fewer than 8 leaf children is split; roots have no parent, so when
//                   any leaf has level >= 1 every level-0 leaf is split (level-0 transitions cannot be grouped 2x2)
//   transition face a face of a level-i leaf whose centre key is a vertex (it is covered by four fine faces)
//   components      around a transition node v the level-i leaves having v as a corner, grouped by shared
//                   faces through v (link of v = the cells' corner triangles; two triangles share a link edge
//                   when the cells share a face at v, fine cells' edges scaled x2 to level i)
//   pillowable      a component is pillowable iff its link is a closed disk (V - E + F = 1, connected fans at
//                   every link vertex) and a pillow direction d with d . n > 0 for every inward transition-face
//                   normal n exists (the normalised sum of the distinct normals, or the max-min direction when
//                   the sum is worse: pillow_direction), restricted to the plane / line of the component's
//                   boundary faces at v (at most two distinct boundary planes), so the boundary stays in place
//   pillow          one copy per component at v + pillow_distance * (shortest coarse edge at v) * d
//   template        the 7-hex quarter template of two_refinement_template.hpp per transition face, mirrored
//                   with the cell's position in its parent (parametric frame), placed by the bilinear rule
//   numeric check   every output hex must have scaled Jacobian > 0: the offsets of the copies of a bad hex shrink
//                   by 3/4 (up to 8 times), then the coarse leaf of a still bad hex is split
//   optimisation    guarded optimisation (quality/optimize.hpp, optimize_worst) of the new interior nodes (pillow
//                   copies, template nodes); the tree's vertices and every boundary node stay, so the volume
//                   is exact and no hex gets worse than its vertex's worst neighbour was (rd_optimise_passes)
// Propagation: the pillowability test works on the node's link alone (link_components: coarse / fine labels on
// the leaves' corner triangles), so at an unpillowable node the smallest sibling group whose split makes every
// component at the node pillowable is found by relabelling its triangles fine; only that group is returned
// for splitting (every cell of the failing components when no single group does). Measured on the default
// pipeline's bunny tree (--tree rd): 65 rounds and 56,776 -> 212,792 leaves before, 5 rounds and 71,168 after.
// Unpillowable nodes and leaves of bad hexes are returned for splitting (the caller re-balances and iterates).
#pragma once
#include <algorithm>
#include <array>
#include <cstdint>
#include <numeric>
#include <vector>

#include "../core/hex_topology.hpp"
#include "../quality/optimize.hpp"
#include "../quality/scaled_jacobian.hpp"
#include "conform.hpp"
#include "detail/key_map.hpp"
#include "transition_analysis.hpp"
#include "two_refinement_template.hpp"

HEXGEN_NAMESPACE_BEGIN

namespace detail {

/// Guarded optimisation of the RD path's new nodes, used when ConformOptions::smoothing_sweeps == 0 (the
/// default; > 0: that many passes at ConformOptions::smoothing_threshold; < 0: off). Measured on the sphere
/// band (default pipeline tree, 26k template hexes): min scaled Jacobian 0.004 -> 0.11, hexes below 0.2
/// 5,500 -> 800, at about the conform time again.
inline constexpr int rd_optimise_passes = 4;
inline constexpr double rd_optimise_threshold = 0.3;

/// True when every leaf is an axis-aligned cube (corner 1, 3, 4 along +x, +y, +z by the level's edge).
inline bool is_axis_cube_mesh(const LeafMesh& lm) {
    for (Index c = 0; c < lm.num_leaves(); ++c) {
        const std::int64_t h = std::int64_t{1} << (lm.max_level - lm.level[c]);
        const GridKey& k0 = lm.keys[lm.hexes[c][0]];
        const int axis_corner[3] = {1, 3, 4};
        for (int a = 0; a < 3; ++a) {
            const GridKey& k = lm.keys[lm.hexes[c][axis_corner[a]]];
            for (int d = 0; d < 3; ++d)
                if (k[d] - k0[d] != (d == a ? h : 0)) return false;
        }
    }
    return true;
}

inline GridKey key_sub(const GridKey& a, const GridKey& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline GridKey key_cross(const GridKey& a, const GridKey& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline GridKey key_reduce(GridKey a) {
    std::int64_t g = std::gcd(std::gcd(a[0] < 0 ? -a[0] : a[0], a[1] < 0 ? -a[1] : a[1]), a[2] < 0 ? -a[2] : a[2]);
    if (g > 1)
        for (auto& x : a) x /= g;
    return a;
}
inline Point glerp(const Point& a, const Point& b, double t) { return a + t * (b - a); }
constexpr int generic_axis_perm_sign(int u, int w, int k) { return ((u + 1) % 3 == w && (w + 1) % 3 == k) ? 1 : -1; }
struct GenericSideKey {
    Index a = 0, b = 0, slot = 0, pad = 0;
    bool operator==(const GenericSideKey& o) const { return a == o.a && b == o.b && slot == o.slot; }
};
inline Vec3 key_vec(const GridKey& a) { return Vec3(double(a[0]), double(a[1]), double(a[2])); }

/// Sibling groups by parent id (roots excluded), CSR.
struct ParentGroups {
    std::vector<Index> group_of_leaf;  ///< invalid_index for roots
    std::vector<Index> offset, members;
    explicit ParentGroups(const LeafMesh& lm) {
        struct PKey {
            std::int64_t v;
            bool operator==(const PKey& o) const { return v == o.v; }
        };
        const Index nc = lm.num_leaves();
        FlatKeyMap<PKey> id(static_cast<std::size_t>(nc) / 4 + 16);
        group_of_leaf.assign(nc, invalid_index);
        Index ng = 0;
        for (Index c = 0; c < nc; ++c) {
            if (lm.level[c] == 0) continue;
            const Index g = id.insert(PKey{lm.parent[c]}, ng);
            if (g == ng) ++ng;
            group_of_leaf[c] = g;
        }
        offset.assign(static_cast<std::size_t>(ng) + 1, 0);
        for (Index c = 0; c < nc; ++c)
            if (group_of_leaf[c] != invalid_index) ++offset[group_of_leaf[c] + 1];
        for (Index g = 0; g < ng; ++g) offset[g + 1] += offset[g];
        members.resize(offset.back());
        std::vector<Index> fill(offset.begin(), offset.end() - 1);
        for (Index c = 0; c < nc; ++c)
            if (group_of_leaf[c] != invalid_index) members[fill[group_of_leaf[c]]++] = c;
    }
    Index size(Index g) const { return offset[g + 1] - offset[g]; }
};

/// Sibling rule for parallelepiped trees (see the header comment).
inline std::vector<Index> generic_sibling_splits(const LeafMesh& lm, const ParentGroups& G) {
    std::vector<Index> out;
    bool any_fine = false;
    for (Index c = 0; c < lm.num_leaves(); ++c) any_fine = any_fine || lm.level[c] > 0;
    for (Index c = 0; c < lm.num_leaves(); ++c) {
        if (lm.level[c] == 0) {
            if (any_fine) out.push_back(c);
        } else if (G.size(G.group_of_leaf[c]) < 8) {
            out.push_back(c);
        }
    }
    return out;
}

/// The leaves plus all their siblings, sorted, unique.
inline std::vector<Index> with_siblings(std::vector<Index> cells, const ParentGroups& G) {
    const std::size_t n = cells.size();
    for (std::size_t i = 0; i < n; ++i) {
        const Index g = G.group_of_leaf[cells[i]];
        if (g == invalid_index) continue;
        for (Index j = G.offset[g]; j < G.offset[g + 1]; ++j) cells.push_back(G.members[j]);
    }
    std::sort(cells.begin(), cells.end());
    cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
    return cells;
}

/// Pillow direction of a coarse component: unit d maximising min_i d . n_i over the inward transition-face
/// normals n (the normalised sum of the distinct normals when that is as good; else the best of the max-min
/// candidates: single normals, bisectors of pairs, equal-angle directions of triples), restricted to the plane
/// (one boundary normal) or line (two) of the component's boundary faces at the node. Zero when no candidate
/// has min_i d . n_i >= 1e-3 (the node is not pillowable with a straight pillow edge).
inline Vec3 pillow_direction(const std::vector<Vec3>& n, const std::vector<GridKey>& boundary) {
    Eigen::Matrix3d P = Eigen::Matrix3d::Identity();
    if (boundary.size() == 1) {
        const Vec3 N = key_vec(boundary[0]).normalized();
        P -= N * N.transpose();
    } else if (boundary.size() == 2) {
        const Vec3 L = key_vec(key_cross(boundary[0], boundary[1]));
        if (L.squaredNorm() == 0) {
            const Vec3 N = key_vec(boundary[0]).normalized();
            P -= N * N.transpose();
        } else {
            const Vec3 l = L.normalized();
            P = l * l.transpose();
        }
    }
    auto score = [&](Vec3 d) {
        d = P * d;
        const double len = d.norm();
        if (len < 1e-12) return -2.0;
        d /= len;
        double m = 2.0;
        for (const Vec3& x : n) m = std::min(m, d.dot(x));
        return m;
    };
    Vec3 sum = Vec3::Zero();
    for (const Vec3& x : n) sum += x;
    std::vector<Vec3> cand;
    cand.push_back(sum);
    const std::size_t k = n.size();
    for (std::size_t i = 0; i < k; ++i) {
        cand.push_back(n[i]);
        for (std::size_t j = i + 1; j < k; ++j) {
            cand.push_back(n[i] + n[j]);
            for (std::size_t l = j + 1; l < k; ++l) {
                Eigen::Matrix3d M;
                M.row(0) = n[i].transpose();
                M.row(1) = n[j].transpose();
                M.row(2) = n[l].transpose();
                if (std::abs(M.determinant()) > 1e-9) cand.push_back(M.inverse() * Vec3::Ones());
            }
        }
    }
    if (boundary.size() == 2) {  // on a line: both senses
        const std::size_t m = cand.size();
        for (std::size_t i = 0; i < m; ++i) cand.push_back(-cand[i]);
    }
    const double sum_score = score(sum);
    double best = sum_score;
    Vec3 bd = sum;
    for (const Vec3& c : cand) {
        const double q = score(c);
        if (q > best + 1e-9) {
            best = q;
            bd = c;
        }
    }
    if (sum_score >= 0.999 * best && sum_score > 0) bd = sum;
    if (best < 1e-3 && !(sum_score >= 1e-3)) return Vec3::Zero();
    return (P * bd).normalized();
}

/// The link of a transition node v: one triangle per leaf having v as a corner, its vertices the leaf's three
/// edge directions at v as exact keys (fine leaves' edges doubled to the coarse level), so that two triangles
/// share a link edge exactly when their leaves share a face through v.
struct LinkTri {
    Index cell;
    int corner;              ///< corner of the leaf at v
    std::array<int, 3> lv;   ///< link vertices, in hex_topology::corner_neighbors order
};
struct NodeLink {
    std::vector<GridKey> lverts;
    std::vector<LinkTri> tris;
    std::vector<std::array<int, 3>> adj;  ///< triangle across link edge (lv[e], lv[e+1]); -1: domain boundary
    void connect() {
        const int nt = static_cast<int>(tris.size());
        adj.assign(tris.size(), {-1, -1, -1});
        for (int t = 0; t < nt; ++t)
            for (int e = 0; e < 3; ++e) {
                const int a = tris[t].lv[e], b = tris[t].lv[(e + 1) % 3];
                for (int s = 0; s < nt && adj[t][e] < 0; ++s) {
                    if (s == t) continue;
                    for (int f = 0; f < 3; ++f) {
                        const int c = tris[s].lv[f], d = tris[s].lv[(f + 1) % 3];
                        if ((a == c && b == d) || (a == d && b == c)) adj[t][e] = s;
                    }
                }
            }
    }
};

/// A face-connected group of coarse leaves around a transition node and whether it can be pillowed.
struct LinkComponent {
    std::vector<int> tris;
    int why = 0;            ///< 0 pillowable, 1 not a disk, 2 boundary faces not coplanar, 3 no transition face,
                            ///< 4 no pillow direction
    Vec3 dir = Vec3::Zero(); ///< unit pillow direction (why == 0)
};

/// Components of the coarse triangles (coarse[t] != 0) of a node link, each tested for pillowability (see the
/// header comment): transition faces are the link edges between a coarse and a fine triangle (normal into the
/// coarse triangle), boundary faces the link edges without a neighbour.
inline std::vector<LinkComponent> link_components(const NodeLink& L, const std::vector<std::uint8_t>& coarse) {
    const int nt = static_cast<int>(L.tris.size());
    std::vector<int> comp(nt, -1);
    std::vector<LinkComponent> out;
    for (int s0 = 0; s0 < nt; ++s0) {
        if (!coarse[s0] || comp[s0] >= 0) continue;
        const int id = static_cast<int>(out.size());
        out.emplace_back();
        std::vector<int> stack{s0};
        comp[s0] = id;
        while (!stack.empty()) {
            const int t = stack.back();
            stack.pop_back();
            out[id].tris.push_back(t);
            for (int e = 0; e < 3; ++e) {
                const int s = L.adj[t][e];
                if (s >= 0 && coarse[s] && comp[s] < 0) {
                    comp[s] = id;
                    stack.push_back(s);
                }
            }
        }
    }
    for (LinkComponent& k : out) {
        std::sort(k.tris.begin(), k.tris.end());
        // disk: V - E + F = 1 and the triangles at every link vertex form one fan
        std::vector<int> vs;
        int half_edges = 0, boundary_edges = 0;
        for (int t : k.tris)
            for (int e = 0; e < 3; ++e) {
                vs.push_back(L.tris[t].lv[e]);
                const int s = L.adj[t][e];
                ++half_edges;
                boundary_edges += !(s >= 0 && comp[s] == comp[t]);
            }
        std::sort(vs.begin(), vs.end());
        vs.erase(std::unique(vs.begin(), vs.end()), vs.end());
        const int E = (half_edges + boundary_edges) / 2, F = static_cast<int>(k.tris.size());
        bool disk = static_cast<int>(vs.size()) - E + F == 1;
        for (std::size_t wi = 0; wi < vs.size() && disk; ++wi) {
            const int w = vs[wi];
            std::vector<int> at;
            for (int t : k.tris)
                if (L.tris[t].lv[0] == w || L.tris[t].lv[1] == w || L.tris[t].lv[2] == w) at.push_back(t);
            std::vector<int> st{at[0]}, seen{at[0]};
            while (!st.empty()) {
                const int a = st.back();
                st.pop_back();
                for (int e = 0; e < 3; ++e) {
                    if (L.tris[a].lv[e] != w && L.tris[a].lv[(e + 1) % 3] != w) continue;
                    const int s = L.adj[a][e];
                    if (s < 0 || comp[s] != comp[a] || std::find(seen.begin(), seen.end(), s) != seen.end()) continue;
                    seen.push_back(s);
                    st.push_back(s);
                }
            }
            disk = seen.size() == at.size();
        }
        if (!disk) {
            k.why = 1;
            continue;
        }
        std::vector<GridKey> normals, bnormals;
        for (int t : k.tris)
            for (int e = 0; e < 3; ++e) {
                const int s = L.adj[t][e];
                if (s >= 0 && coarse[s]) continue;
                const GridKey& a = L.lverts[L.tris[t].lv[e]];
                const GridKey& b = L.lverts[L.tris[t].lv[(e + 1) % 3]];
                const GridKey& c = L.lverts[L.tris[t].lv[(e + 2) % 3]];
                GridKey n = key_reduce(key_cross(a, b));
                if (n[0] * c[0] + n[1] * c[1] + n[2] * c[2] < 0) n = GridKey{-n[0], -n[1], -n[2]};  // into the triangle
                if (s >= 0) {
                    if (std::find(normals.begin(), normals.end(), n) == normals.end()) normals.push_back(n);
                } else {
                    const GridKey o{-n[0], -n[1], -n[2]};
                    if (std::find(bnormals.begin(), bnormals.end(), o) == bnormals.end()) bnormals.push_back(o);
                }
            }
        if (bnormals.size() > 2) {
            k.why = 2;
            continue;
        }
        if (normals.empty()) {
            k.why = 3;
            continue;
        }
        std::vector<Vec3> nu;
        for (const GridKey& n : normals) nu.push_back(key_vec(n).normalized());
        k.dir = pillow_direction(nu, bnormals);
        if (k.dir.squaredNorm() == 0) k.why = 4;
    }
    return out;
}

/// Result of one generic build attempt.
struct GenericAttempt {
    HexMesh mesh;
    std::vector<Index> split;  ///< leaves to split (with siblings added by the caller); empty: mesh is valid
    std::int64_t transition_faces = 0, transition_nodes = 0, pillow_nodes = 0, unpillowable = 0, bad_hexes = 0;
    std::vector<InterfaceSummary> interfaces;
    std::array<std::int64_t, 5> reasons{};  ///< components: [0] pillowable, [1] not a disk, [2] boundary faces not
                                            ///< coplanar, [3] no pillow direction, [4] direction not positive
};

/// One build attempt on a leaf mesh that satisfies the sibling rule (see the header comment).
inline GenericAttempt build_generic_two_refinement(const LeafMesh& lm, const ParentGroups& G, const ConformOptions& opt) {
    namespace T = two_refinement_template;
    namespace H = hex_topology;
    GenericAttempt R;
    const Index nv = lm.num_vertices(), nc = lm.num_leaves();
    FlatKeyMap<GridKey> vertex_of_key(lm.keys.size());
    for (Index v = 0; v < nv; ++v) vertex_of_key.insert(lm.keys[v], v);
    // vertex -> incident leaves
    std::vector<Index> vstart(static_cast<std::size_t>(nv) + 1, 0), vcell(static_cast<std::size_t>(nc) * 8);
    for (const Hex& h : lm.hexes)
        for (Index v : h) ++vstart[v + 1];
    for (Index v = 0; v < nv; ++v) vstart[v + 1] += vstart[v];
    {
        std::vector<Index> fill(vstart.begin(), vstart.end() - 1);
        for (Index c = 0; c < nc; ++c)
            for (Index v : lm.hexes[c]) vcell[fill[v]++] = c;
    }
    auto key_at = [&](Index c, double x, double y, double z) {
        // exact: x, y, z are multiples of 1/2 and the cell edges are even at levels below max_level
        const GridKey& k0 = lm.keys[lm.hexes[c][0]];
        const GridKey e0 = key_sub(lm.keys[lm.hexes[c][1]], k0), e1 = key_sub(lm.keys[lm.hexes[c][3]], k0),
                      e2 = key_sub(lm.keys[lm.hexes[c][4]], k0);
        GridKey k;
        for (int d = 0; d < 3; ++d)
            k[d] = k0[d] + static_cast<std::int64_t>(2 * x) * e0[d] / 2 + static_cast<std::int64_t>(2 * y) * e1[d] / 2 +
                   static_cast<std::int64_t>(2 * z) * e2[d] / 2;
        return k;
    };
    // transition faces
    std::vector<std::uint8_t> face_mask(nc, 0);
    parallel_for(static_cast<std::size_t>(nc), opt.threads, [&](std::size_t ci) {
        const Index c = static_cast<Index>(ci);
        if (lm.level[c] >= lm.max_level) return;
        std::uint8_t mask = 0;
        for (int f = 0; f < 6; ++f) {
            const GridKey& a = lm.keys[lm.hexes[c][H::faces[f][0]]];
            const GridKey& b = lm.keys[lm.hexes[c][H::faces[f][2]]];
            const GridKey q{(a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2};
            if (vertex_of_key.find(q) != invalid_index) mask |= static_cast<std::uint8_t>(1u << f);
        }
        face_mask[c] = mask;
    });
    std::vector<TransitionFace> faces;
    std::vector<std::int8_t> node_level(nv, -1);
    std::vector<Index> nodes;
    int top = -1;
    for (Index c = 0; c < nc; ++c) {
        if (!face_mask[c]) continue;
        if (lm.level[c] == 0) throw Error("conform: level-0 transition face (sibling rule not applied)");
        top = std::max<int>(top, lm.level[c]);
        for (int f = 0; f < 6; ++f) {
            if (!((face_mask[c] >> f) & 1)) continue;
            faces.push_back({c, static_cast<std::int8_t>(f), lm.level[c]});
            for (int j = 0; j < 4; ++j) {
                const Index v = lm.hexes[c][H::faces[f][j]];
                if (node_level[v] < 0) {
                    node_level[v] = lm.level[c];
                    nodes.push_back(v);
                } else if (node_level[v] != lm.level[c]) {
                    throw Error("conform: a node lies on two level interfaces: leaves are not strongly balanced",
                                ErrorLocation{{}, -1, -1, c});
                }
            }
        }
    }
    // per node: components, direction, distance
    struct Comp {
        Index vertex;
        Vec3 copy;  ///< offset of the copy from the node
        bool ok;
        int why;
    };
    const std::size_t nn = nodes.size();
    std::vector<std::vector<Comp>> comps(nn);
    std::vector<std::vector<std::pair<Index, int>>> comp_cells(nn);  // (leaf, component) per node
    std::vector<std::vector<Index>> node_fail(nn);
    parallel_for(nn, opt.threads, [&](std::size_t ni) {
        const Index v = nodes[ni];
        const int L = node_level[v];
        NodeLink link;
        auto lvert = [&](const GridKey& e) {
            for (std::size_t i = 0; i < link.lverts.size(); ++i)
                if (link.lverts[i] == e) return static_cast<int>(i);
            link.lverts.push_back(e);
            return static_cast<int>(link.lverts.size() - 1);
        };
        std::vector<std::uint8_t> coarse;
        for (Index i = vstart[v]; i < vstart[v + 1]; ++i) {
            const Index c = vcell[i];
            const int l = lm.level[c];
            if (l != L && l != L + 1)
                throw Error("conform: leaves of levels " + std::to_string(L) + " and " + std::to_string(l) +
                                " meet at a transition node: not strongly balanced",
                            ErrorLocation{{}, -1, -1, c});
            int j = 0;
            while (lm.hexes[c][j] != v) ++j;
            LinkTri t{c, j, {}};
            for (int e = 0; e < 3; ++e) {
                GridKey d = key_sub(lm.keys[lm.hexes[c][H::corner_neighbors[j][e]]], lm.keys[v]);
                if (l != L)
                    for (auto& x : d) x *= 2;
                t.lv[e] = lvert(d);
            }
            link.tris.push_back(t);
            coarse.push_back(l == L);
        }
        link.connect();
        std::vector<LinkComponent> lc = link_components(link, coarse);
        bool all_ok = true;
        for (const LinkComponent& k : lc) all_ok = all_ok && k.why == 0;
        if (!all_ok) {
            // smallest sibling group at v whose split makes every component at v pillowable (the split
            // turns the group's triangles of the link fine); none: split every cell of the failing components
            const int nt = static_cast<int>(link.tris.size());
            int best = -1;
            std::size_t best_size = ~std::size_t{0};
            for (int t = 0; t < nt; ++t) {
                if (!coarse[t]) continue;
                const Index g = G.group_of_leaf[link.tris[t].cell];
                bool first = true;  // evaluate each group once
                for (int s = 0; s < t && first; ++s)
                    if (coarse[s] && G.group_of_leaf[link.tris[s].cell] == g) first = false;
                if (!first) continue;
                std::vector<std::uint8_t> relabel = coarse;
                std::size_t size = 0;
                for (int s = 0; s < nt; ++s)
                    if (coarse[s] && G.group_of_leaf[link.tris[s].cell] == g) relabel[s] = 0, ++size;
                bool ok = true;
                for (const LinkComponent& k : link_components(link, relabel)) ok = ok && k.why == 0;
                if (ok && size < best_size) best = t, best_size = size;
            }
            if (best >= 0) {
                const Index g = G.group_of_leaf[link.tris[best].cell];
                for (int s = 0; s < nt; ++s)
                    if (coarse[s] && G.group_of_leaf[link.tris[s].cell] == g) node_fail[ni].push_back(link.tris[s].cell);
            } else {
                for (const LinkComponent& k : lc)
                    if (k.why != 0)
                        for (int t : k.tris) node_fail[ni].push_back(link.tris[t].cell);
            }
        }
        for (std::size_t cc = 0; cc < lc.size(); ++cc) {
            const LinkComponent& k = lc[cc];
            Comp out{v, Vec3::Zero(), k.why == 0, k.why};
            if (out.ok) {
                double shortest = 1e300;
                for (int t : k.tris) {
                    const Index c = link.tris[t].cell;
                    for (int e = 0; e < 3; ++e)
                        shortest = std::min(shortest, (lm.points[lm.hexes[c][H::corner_neighbors[link.tris[t].corner][e]]] - lm.points[v]).norm());
                }
                out.copy = opt.pillow_distance * shortest * k.dir;
            }
            comps[ni].push_back(out);
            for (int t : k.tris) comp_cells[ni].push_back({link.tris[t].cell, static_cast<int>(cc)});
        }
    }, 64);
    R.transition_faces = static_cast<std::int64_t>(faces.size());
    R.transition_nodes = static_cast<std::int64_t>(nn);
    {
        std::vector<InterfaceSummary> per(static_cast<std::size_t>(std::max(top + 1, 0)));
        for (int l = 0; l <= top; ++l) per[l].level = l;
        std::vector<std::uint8_t> seen(nc, 0);
        for (const TransitionFace& t : faces) {
            ++per[t.level].transition_faces;
            if (!seen[t.leaf]) {
                seen[t.leaf] = 1;
                ++per[t.level].transition_elements;
            }
        }
        for (std::size_t i = 0; i < nn; ++i) {
            InterfaceSummary& s = per[node_level[nodes[i]]];
            ++s.transition_nodes;
            if (comps[i].size() != 1) ++s.non_manifold_nodes;
            if (!node_fail[i].empty()) ++s.unpillowable_nodes;
        }
        for (auto& s : per)
            if (s.transition_faces) R.interfaces.push_back(s);
    }
    for (std::size_t i = 0; i < nn; ++i) {
        if (!node_fail[i].empty()) ++R.unpillowable;
        for (const Comp& c : comps[i]) ++R.reasons[c.why];
        R.split.insert(R.split.end(), node_fail[i].begin(), node_fail[i].end());
    }
    if (!R.split.empty()) return R;

    // pillow; a hex that comes out inverted first scales the offsets of the copies it uses by 3/4 (up to
    // shrink_rounds times), then its coarse leaf is split
    constexpr int shrink_rounds = 8;
    Index total_copies = 0;
    for (std::size_t i = 0; i < nn; ++i) total_copies += static_cast<Index>(comps[i].size());
    std::vector<double> factor(total_copies, 1.0);
    HexMesh& mesh = R.mesh;
    std::vector<std::int32_t> level, transition;
    for (int round = 0;; ++round) {
    mesh.points = lm.points;
    mesh.hexes = lm.hexes;
    R.bad_hexes = 0;
    R.split.clear();
    for (std::size_t i = 0; i < nn; ++i) {
        const Index base = static_cast<Index>(mesh.points.size());
        for (const Comp& c : comps[i]) mesh.points.push_back(lm.points[c.vertex] + factor[mesh.points.size() - nv] * c.copy);
        for (const auto& [cell, cc] : comp_cells[i]) {
            int j = 0;
            while (lm.hexes[cell][j] != nodes[i]) ++j;
            mesh.hexes[cell][j] = base + cc;
        }
    }
    const Index ncopy = static_cast<Index>(mesh.points.size()) - nv;
    R.pillow_nodes = ncopy;
    // templates
    level.assign(lm.level.begin(), lm.level.end());
    transition.assign(nc, 0);
    std::vector<Index> source(nc);
    std::iota(source.begin(), source.end(), Index{0});
    std::vector<Index> vertical(static_cast<std::size_t>(ncopy) * 2, invalid_index);
    FlatKeyMap<GenericSideKey> side(faces.size() * 3);
    mesh.hexes.reserve(nc + faces.size() * T::num_hexes);
    for (const TransitionFace& t : faces) {
        const Index c = t.leaf;
        const int f = t.face;
        const int k = face_axis[f], s = face_sign[f];
        const int u = k == 0 ? 1 : 0, w = k == 2 ? 1 : 2;
        // position of c in its parent: the parent centre is the corner of c shared by all 8 siblings
        const Index g = G.group_of_leaf[c];
        GridKey sum{0, 0, 0};
        for (Index i = G.offset[g]; i < G.offset[g + 1]; ++i) {
            const Index sc = G.members[i];
            for (int d = 0; d < 3; ++d) sum[d] += lm.keys[lm.hexes[sc][0]][d] + lm.keys[lm.hexes[sc][6]][d];
        }
        const GridKey centre{sum[0] / 16, sum[1] / 16, sum[2] / 16};
        int jc = -1;
        for (int j = 0; j < 8; ++j)
            if (lm.keys[lm.hexes[c][j]] == centre) jc = j;
        HEXGEN_ASSERT(jc >= 0, "the parent centre is a corner of each child");
        const bool lowU = H::corner_coords[jc][u] == 1, lowW = H::corner_coords[jc][w] == 1;
        const int sX = lowU ? 1 : -1, sY = lowW ? 1 : -1;
        Index fine[3][3], copy[2][2];
        for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b) {
                double r[3];
                r[k] = s > 0 ? 1.0 : 0.0;
                r[u] = lowU ? 0.5 * a : 1.0 - 0.5 * a;
                r[w] = lowW ? 0.5 * b : 1.0 - 0.5 * b;
                fine[a][b] = vertex_of_key.find(key_at(c, r[0], r[1], r[2]));
                HEXGEN_ASSERT(fine[a][b] != invalid_index, "fine node of a transition face exists");
                if (a % 2 == 0 && b % 2 == 0) {
                    copy[a / 2][b / 2] = mesh.hexes[c][corner_index(int(r[0]), int(r[1]), int(r[2]))];
                    HEXGEN_ASSERT(copy[a / 2][b / 2] >= nv, "transition face corner has a pillow copy");
                }
            }
        const bool flip = sX * sY * (-s) * generic_axis_perm_sign(u, w, k) < 0;
        auto position = [&](const std::array<double, 3>& r) {
            const double fx = 2 * r[0], fy = 2 * r[1];
            const int i0 = fx >= 1 ? 1 : 0, j0 = fy >= 1 ? 1 : 0;
            const double tx = fx - i0, ty = fy - j0;
            const auto& p = mesh.points;
            const Point B = glerp(glerp(p[fine[i0][j0]], p[fine[i0 + 1][j0]], tx), glerp(p[fine[i0][j0 + 1]], p[fine[i0 + 1][j0 + 1]], tx), ty);
            const Point Tt = glerp(glerp(p[copy[0][0]], p[copy[1][0]], r[0]), glerp(p[copy[0][1]], p[copy[1][1]], r[0]), r[1]);
            return glerp(B, Tt, r[2]);
        };
        auto fresh = [&](const std::array<double, 3>& r) {
            const Index id = static_cast<Index>(mesh.points.size());
            mesh.points.push_back(position(r));
            return id;
        };
        static constexpr int edge_ends[4][2][2] = {{{0, 0}, {1, 0}}, {{1, 0}, {1, 1}}, {{0, 1}, {1, 1}}, {{0, 0}, {0, 1}}};
        Index id[T::num_nodes];
        for (int i = 0; i < T::num_nodes; ++i) {
            const TemplateNode& n = T::nodes[i];
            const auto& r = opt.tuned_template ? n.tuned : n.canonical;
            switch (n.kind) {
                case TemplateNodeKind::Fine: id[i] = fine[n.a][n.b]; break;
                case TemplateNodeKind::Copy: id[i] = copy[n.a][n.b]; break;
                case TemplateNodeKind::Vertical: {
                    Index& slot = vertical[static_cast<std::size_t>(copy[n.a][n.b] - nv) * 2 + n.slot];
                    if (slot == invalid_index) slot = fresh(r);
                    id[i] = slot;
                    break;
                }
                case TemplateNodeKind::Side: {
                    const auto& e = edge_ends[n.edge];
                    Index ca = copy[e[0][0]][e[0][1]], cb = copy[e[1][0]][e[1][1]];
                    if (ca > cb) std::swap(ca, cb);
                    const GenericSideKey key{ca, cb, n.slot, 0};
                    Index got = side.find(key);
                    if (got == invalid_index) got = side.insert(key, fresh(r));
                    id[i] = got;
                    break;
                }
                case TemplateNodeKind::Interior: id[i] = fresh(r); break;
            }
        }
        for (const auto& hx : T::hexes) {
            Hex out;
            for (int j = 0; j < 8; ++j) out[j] = id[hx[flip ? (j + 4) % 8 : j]];
            mesh.hexes.push_back(out);
            level.push_back(t.level);
            transition.push_back(1);
            source.push_back(c);
        }
    }
    // numeric check on the real positions
    std::vector<std::uint8_t> bad(mesh.hexes.size(), 0);
    parallel_for(mesh.hexes.size(), opt.threads, [&](std::size_t i) {
        bad[i] = !(scaled_jacobian(mesh.corners(static_cast<Index>(i))) > 0.0);
    });
    bool any_bad = false;
    for (std::size_t i = 0; i < bad.size(); ++i) any_bad = any_bad || bad[i];
    if (!any_bad) break;
    if (round < shrink_rounds) {
        std::vector<std::uint8_t> shrink(ncopy, 0);
        for (std::size_t i = 0; i < bad.size(); ++i)
            if (bad[i])
                for (Index q : mesh.hexes[i])
                    if (q >= nv && q < nv + ncopy) shrink[q - nv] = 1;
        for (Index q = 0; q < ncopy; ++q)
            if (shrink[q]) factor[q] *= 0.75;
        continue;
    }
    for (std::size_t i = 0; i < bad.size(); ++i)
        if (bad[i]) {
            ++R.bad_hexes;
            R.split.push_back(source[i]);
        }
    return R;
    }
    mesh.cell_attributes["level"] = std::move(level);
    mesh.cell_attributes["transition"] = std::move(transition);
    compute_boundary(mesh);
    // guarded optimisation of the new interior nodes (pillow copies and template nodes; the tree's vertices and
    // every boundary node stay): the minimum scaled Jacobian around a moved node never decreases
    const int passes = opt.smoothing_sweeps > 0 ? opt.smoothing_sweeps : opt.smoothing_sweeps < 0 ? 0 : rd_optimise_passes;
    if (passes > 0) {
        OptimizeOptions oo;
        oo.threshold = opt.smoothing_sweeps > 0 ? opt.smoothing_threshold : rd_optimise_threshold;
        oo.max_passes = passes;
        oo.move_boundary = false;
        oo.threads = opt.threads;
        oo.max_seconds = 0;  // bounded by the passes: the result does not depend on the machine
        oo.locked.assign(mesh.points.size(), 0);
        std::fill(oo.locked.begin(), oo.locked.begin() + nv, std::uint8_t{1});
        optimize_worst(mesh, NoSurface{}, oo);
    }
    return R;
}

}  // namespace detail

HEXGEN_NAMESPACE_END
