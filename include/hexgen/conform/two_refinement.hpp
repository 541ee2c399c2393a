// hexgen/conform/two_refinement.hpp
// TwoRefinement: the conform policy of Zhang, Liang, Xu (paper §2.2, §3) for octrees: pairing (sibling
// rule), non-manifold fix-ups by extra refinement, coarse-side pillowing and the 2-refinement template.
//
//   ConformResult conform_two_refinement(TreeT& tree, const ConformOptions& = {});
//   ConformResult conform_two_refinement(TreeT& tree, std::span<const std::int32_t> refine_once,
//                                        const ConformOptions& = {});   // split these leaf handles first
//   ConformResult conform<TwoRefinement>(tree, options);                // the common interface (conform.hpp)
//   HexMesh build_two_refinement_mesh(const LeafMesh&, const ConformOptions&, ConformReport&);
//
// Steps of run() on an octree: balance; then the refinement closure of detail/refinement_closure.hpp in one
// pass on a hash map of cells (strong balance + block rule: the split cells of each level form 2x2x2 blocks on
// a grid shifted per refined region by the offset that needs the fewest extra splits, 0 = octree siblings + every
// transition node pillowable), the closure's splits applied to the tree; the loop around it re-checks and
// terminates (splits only grow, bounded by full refinement; ConformOptions::max_iterations = 0: no cap) at a
// fixed point; then build: pillow (pillow.hpp), and replace every pillow hex by the 7-hex quarter template
// (two_refinement_template.hpp), mirrored so that its macro-face corner and pair direction agree with its
// 2x2 group (groups on the shifted block grid of the refined region across the face). New nodes sit at (1-Z) B(X,Y) + Z T(X,Y), B the piecewise-bilinear map of the 3x3 fine nodes,
// T the bilinear map of the 4 copies (note §3.3); nodes shared by neighbouring templates are keyed
// topologically (the copy at a pillow edge, the two copies of a pillow side face, a slot) so both sides use
// one node. Optional (ConformOptions::smoothing_sweeps): local optimisation of the new nodes around hexes
// below ConformOptions::smoothing_threshold (boundary nodes slide in their box plane).
// Octree (CubeCell) leaves take the axis-pattern path below; any other parallelepiped tree (RhombicCell) takes the
// topological + geometric path of two_refinement_generic.hpp (chosen at run time: leaves not axis cubes).
// Measured (tests/conform): every 2x2x2 pattern inside a coarse neighbourhood and at a domain corner, 1000
// random 4-level forests: all valid; worst min scaled Jacobian 0.204 with the octree template table (0.139
// with the note's tuned table; 0.220 with 8 optimisation sweeps).
#pragma once
#include <bit>
#include <chrono>
#include <concepts>
#include <span>
#include <utility>
#include <vector>

#include "../quality/scaled_jacobian.hpp"
#include "conform.hpp"
#include "pairing.hpp"
#include "pillow.hpp"
#include "detail/refinement_closure.hpp"
#include "two_refinement_generic.hpp"
#include "two_refinement_template.hpp"

HEXGEN_NAMESPACE_BEGIN

namespace detail {

struct SideKey {
    Index a = 0, b = 0, slot = 0, pad = 0;
    bool operator==(const SideKey& o) const { return a == o.a && b == o.b && slot == o.slot; }
};

inline Point lerp(const Point& a, const Point& b, double t) { return a + t * (b - a); }

/// Determinant sign of the permutation (u, w, k) of (0, 1, 2).
constexpr int axis_perm_sign(int u, int w, int k) { return ((u + 1) % 3 == w && (w + 1) % 3 == k) ? 1 : -1; }

/// Boundary quads of the stage's output: exactly the hex faces lying in a plane of the domain box (the
/// output fills the box conformingly, and its boundary nodes keep their exact box coordinate), in the order
/// and orientation compute_boundary gives, found in one pass without hashing.
inline void box_boundary(HexMesh& mesh, const LeafMesh& lm, int threads = 1) {
    Box domain;
    for (const Point& p : lm.points) domain.extend(p);
    mesh.boundary.clear();
    const std::size_t n = mesh.hexes.size();
    const int blocks = std::max(1, std::min(resolve_threads(threads), static_cast<int>(n / 4096) + 1));
    std::vector<std::vector<BoundaryQuad>> part(blocks);
    parallel_blocks(n, blocks, [&](std::size_t lo, std::size_t hi, int b) {
        for (std::size_t hh = lo; hh < hi; ++hh) {
            const Index h = static_cast<Index>(hh);
            // bit 2a / 2a+1: the corner lies in the plane lo[a] / hi[a]; a face is on the boundary when its
            // four corners share a bit
            std::uint8_t on_plane[8];
            std::uint8_t any = 0;
            for (int j = 0; j < 8; ++j) {
                const Point& p = mesh.points[mesh.hexes[h][j]];
                std::uint8_t bits = 0;
                for (int a = 0; a < 3; ++a)
                    bits |= static_cast<std::uint8_t>((p[a] == domain.lo[a] ? 1u : 0u) << (2 * a) | (p[a] == domain.hi[a] ? 2u : 0u) << (2 * a));
                on_plane[j] = bits;
                any |= bits;
            }
            if (!any) continue;
            for (int f = 0; f < 6; ++f) {
                const auto& fc = hex_topology::faces[f];
                if (on_plane[fc[0]] & on_plane[fc[1]] & on_plane[fc[2]] & on_plane[fc[3]])
                    part[b].push_back({mesh.face(h, f), h, static_cast<std::int8_t>(f), 0});
            }
        }
    }, 4096);
    for (auto& p : part) mesh.boundary.insert(mesh.boundary.end(), p.begin(), p.end());
}

/// Local optimisation of the stage's new nodes (template nodes and pillow copies), only around poor hexes:
/// each sweep takes the hexes with scaled Jacobian below `threshold`, and moves each of their movable corners
/// to the best of a few trial points (along the axes and towards the centroid of its hexes, steps of 20% down
/// to 2% of its mean edge) if that raises the minimum scaled Jacobian of its incident hexes. Coordinates a
/// node shares with the domain box stay fixed (boundary nodes slide in their plane). Serial, deterministic.
inline void optimise_new_nodes(HexMesh& mesh, Index first_new, const Box& domain, int sweeps, double threshold) {
    if (sweeps <= 0 || first_new >= mesh.num_points()) return;
    const Index np = mesh.num_points();
    std::vector<Index> start(np + 1, 0);
    for (const Hex& h : mesh.hexes)
        for (Index v : h) ++start[v + 1];
    for (Index i = 0; i < np; ++i) start[i + 1] += start[i];
    std::vector<Index> inc(start.back());
    std::vector<Index> fill(start.begin(), start.end() - 1);
    for (Index h = 0; h < mesh.num_hexes(); ++h)
        for (Index v : mesh.hexes[h]) inc[fill[v]++] = h;
    auto local_min = [&](Index v) {
        double m = 1.0;
        for (Index i = start[v]; i < start[v + 1]; ++i) m = std::min(m, scaled_jacobian(mesh.corners(inc[i])));
        return m;
    };
    std::vector<double> sj(mesh.hexes.size());
    for (int s = 0; s < sweeps; ++s) {
        for (Index h = 0; h < mesh.num_hexes(); ++h) sj[h] = scaled_jacobian(mesh.corners(h));
        std::vector<Index> nodes;
        for (Index h = 0; h < mesh.num_hexes(); ++h)
            if (sj[h] < threshold)
                for (Index v : mesh.hexes[h])
                    if (v >= first_new) nodes.push_back(v);
        std::sort(nodes.begin(), nodes.end());
        nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
        if (nodes.empty()) return;
        for (Index v : nodes) {
            const Point p0 = mesh.points[v];
            Vec3 lock = Vec3::Ones();
            for (int a = 0; a < 3; ++a)
                if (p0[a] == domain.lo[a] || p0[a] == domain.hi[a]) lock[a] = 0.0;
            Point c = Point::Zero();
            double len = 0;
            int cnt = 0;
            for (Index i = start[v]; i < start[v + 1]; ++i)
                for (Index u : mesh.hexes[inc[i]]) {
                    c += mesh.points[u];
                    len += (mesh.points[u] - p0).norm();
                    ++cnt;
                }
            c /= cnt;
            len /= cnt;
            Vec3 towards = (c - p0).cwiseProduct(lock);
            if (towards.norm() > 0) towards.normalize();
            const Vec3 dirs[7] = {towards, Vec3::UnitX(), -Vec3::UnitX(), Vec3::UnitY(), -Vec3::UnitY(), Vec3::UnitZ(), -Vec3::UnitZ()};
            double best = local_min(v);
            Point bestp = p0;
            for (double step : {0.2, 0.1, 0.05, 0.02}) {
                bool moved = true;
                while (moved) {
                    moved = false;
                    for (const Vec3& d : dirs) {
                        const Vec3 dd = d.cwiseProduct(lock);
                        if (dd.squaredNorm() == 0) continue;
                        mesh.points[v] = bestp + step * len * dd;
                        const double q = local_min(v);
                        if (q > best + 1e-9) {
                            best = q;
                            bestp = mesh.points[v];
                            moved = true;
                        }
                    }
                    mesh.points[v] = bestp;
                }
            }
        }
    }
}


/// The closure's domain flags of `cells` (RefinementClosure::domain) from ConformOptions::domain (empty without).
inline std::vector<std::uint8_t> domain_flags(const LeafCells& cells, const ConformOptions& opt) {
    std::vector<std::uint8_t> f;
    if (!opt.domain) return f;
    f.resize(static_cast<std::size_t>(cells.num_leaves()));
    parallel_for(f.size(), opt.threads, [&](std::size_t c) {
        f[c] = opt.domain(cells.corner[c], cells.level[c], cells.max_level) ? 1 : 0;
    }, 1024);
    return f;
}

/// Block offsets chosen by trial (ConformOptions::offset_trial_budget): per level that has both leaves and split
/// cells, coarse to fine, the closure is run with each of the 8 offsets forced on the level (the levels before
/// it keep their chosen offsets, the later ones the closure's own choice) and the offset with the fewest splits
/// in all is kept; the closure's own choice (per region, by the estimate of its block completion) stays on a
/// tie. With ConformOptions::domain the fewest splits inside the domain first, then in all. Returns the forced
/// offsets (-1 = the closure's choice), all -1 when the trials would exceed the budget.
inline BlockOffsets offsets_by_trial(const LeafCells& cells, const ConformOptions& opt) {
    const int M = cells.max_level;
    BlockOffsets forced(M + 1, -1);
    if (!opt.shifted_blocks || opt.offset_trial_budget <= 0 || !cells.axis_cubes) return forced;
    std::vector<std::uint8_t> has_leaves(M + 1, 0);
    int deepest = 0;
    for (std::int8_t l : cells.level) {
        has_leaves[l] = 1;
        deepest = std::max<int>(deepest, l);
    }
    std::vector<int> levels;
    for (int L = 0; L < deepest; ++L)
        if (has_leaves[L]) levels.push_back(L);
    const std::int64_t work = static_cast<std::int64_t>(cells.num_leaves()) * (8 * static_cast<std::int64_t>(levels.size()) + 1);
    if (levels.empty() || work > opt.offset_trial_budget) return forced;
    const std::vector<std::uint8_t> dom = domain_flags(cells, opt);
    auto total = [&](const BlockOffsets& o) {
        BlockOffsets tmp = o;
        RefinementClosure C(cells, tmp, opt.threads, true, opt.region_offsets);
        C.lookahead_budget = opt.fix_lookahead_budget;
        C.domain = dom;
        C.run();
        return std::pair<std::int64_t, std::int64_t>(dom.empty() ? 0 : C.domain_splits, C.total_splits());
    };
    auto best = total(forced);
    for (int L : levels) {
        int pick = -1;
        for (int o = 0; o < 8; ++o) {
            BlockOffsets t = forced;
            t[L] = static_cast<std::int8_t>(o);
            const auto n = total(t);
            if (n < best) {
                best = n;
                pick = o;
            }
        }
        if (pick >= 0) forced[L] = static_cast<std::int8_t>(pick);
    }
    return forced;
}

/// The tree's leaf cells: its leaf_cells() member when it has one, else taken from its leaf_mesh().
template <class TreeT>
LeafCells tree_leaf_cells(const TreeT& tree) {
    if constexpr (requires { { tree.leaf_cells() } -> std::convertible_to<LeafCells>; }) return tree.leaf_cells();
    else return leaf_cells(tree.leaf_mesh());
}

}  // namespace detail

/// Pillow + templates on a leaf mesh that already satisfies the sibling rule and whose transition nodes are
/// all pillowable (run() guarantees both). Fills the mesh part of the report.
/// `offsets` (per level, bit a = axis a): the block offsets the refined cells were paired with (see
/// detail/refinement_closure.hpp); nullptr or a missing / negative entry means 0 (octree sibling groups).
/// `grid` (takes precedence over `offsets`): the offset of each split cell's region (RefinementClosure::block_grid()).
inline HexMesh build_two_refinement_mesh(const LeafMesh& lm, const detail::LeafIndex& ix, const TransitionAnalysis& A,
                                         const ConformOptions& opt, ConformReport& rep,
                                         const detail::BlockOffsets* offsets = nullptr, const detail::BlockGrid* grid = nullptr) {
    namespace T = two_refinement_template;
    auto t0 = std::chrono::steady_clock::now();
    PillowLayer P = pillow_coarse_side(lm, A, opt.pillow_distance, opt.threads,
                                       lm.hexes.size() + A.faces.size() * T::num_hexes);
    rep.time_pillow_s += detail::seconds_since(t0);
    t0 = std::chrono::steady_clock::now();

    // Four passes, deterministic and with the ids of one serial pass over the faces in order (a node shared
    // by several templates gets its id, and its position, from the first face that uses it):
    //   1. per face (parallel): its 3x3 fine nodes, 4 copies and orientation;
    //   2. serial, integers only: the template's node ids, new ids numbered in order of first use;
    //   3. per face (parallel): positions of the nodes the face created, its 7 hexes at 7 * face.
    HexMesh mesh;
    const Index nv = lm.num_vertices();
    const Index ncopy = static_cast<Index>(P.copy_points.size());
    const Index nleaf = lm.num_leaves();
    const std::size_t nf = A.faces.size();
    struct Frame {
        Index fine[3][3], copy[2][2];
        bool flip;
    };
    std::vector<Frame> frames(nf);
    parallel_for(nf, opt.threads, [&](std::size_t fi) {
        const TransitionFace& t = A.faces[fi];
        Frame& fr = frames[fi];
        const Index c = t.leaf;
        const int f = t.face;
        const std::int64_t h = ix.cell_size(t.level);
        const int k = detail::face_axis[f], s = detail::face_sign[f];
        const int u = k == 0 ? 1 : 0, w = k == 2 ? 1 : 2;
        const GridKey& m = lm.keys[lm.hexes[c][0]];
        // the block offset of the refined cell across the face (the region the face's 2x2 group belongs to)
        GridKey across = m;
        across[k] += s * h;
        const int off = grid ? grid->offset(across, t.level)
                             : offsets && t.level < static_cast<int>(offsets->size()) && (*offsets)[t.level] > 0 ? (*offsets)[t.level] : 0;
        const bool lowU = ((m[u] - ix.lo[u]) / h + ((off >> u) & 1)) % 2 == 0;
        const bool lowW = ((m[w] - ix.lo[w]) / h + ((off >> w) & 1)) % 2 == 0;
        const int sX = lowU ? 1 : -1, sY = lowW ? 1 : -1;
        const std::int64_t u0 = lowU ? m[u] : m[u] + h, w0 = lowW ? m[w] : m[w] + h;
        const std::int64_t plane = m[k] + (s > 0 ? h : 0);
        for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b) {
                GridKey q{};
                q[k] = plane;
                q[u] = u0 + sX * a * h / 2;
                q[w] = w0 + sY * b * h / 2;
                fr.fine[a][b] = ix.vertex_at(q);
                HEXGEN_ASSERT(fr.fine[a][b] != invalid_index, "fine node of a transition face exists");
                if (a % 2 == 0 && b % 2 == 0) {
                    int loc[3];
                    for (int e = 0; e < 3; ++e) loc[e] = static_cast<int>((q[e] - m[e]) / h);
                    fr.copy[a / 2][b / 2] = P.corners[c][detail::corner_index(loc[0], loc[1], loc[2])];
                    HEXGEN_ASSERT(fr.copy[a / 2][b / 2] >= nv, "transition face corner has a pillow copy");
                }
            }
        fr.flip = sX * sY * (-s) * detail::axis_perm_sign(u, w, k) < 0;
    }, 1024);

    static constexpr int edge_ends[4][2][2] = {{{0, 0}, {1, 0}}, {{1, 0}, {1, 1}}, {{0, 1}, {1, 1}}, {{0, 0}, {0, 1}}};
    static_assert(T::num_nodes <= 32, "created-node mask is 32 bits");
    std::vector<std::array<Index, T::num_nodes>> ids(nf);
    std::vector<std::uint32_t> created(nf, 0);
    Index next = nv + ncopy;
    const std::size_t nh = static_cast<std::size_t>(nleaf) + nf * T::num_hexes;
    std::vector<std::int32_t> level, transition;
    // pass 2 on one thread while another lays out the output arrays (independent data)
    parallel_for(2, opt.threads, [&](std::size_t task) {
        if (task == 1) {
            // at most 10 new nodes per face (1 interior, 4 vertical, 5 side): reserved, trimmed by resize below
            mesh.points.reserve(static_cast<std::size_t>(nv + ncopy) + nf * 10);
            mesh.points.assign(lm.points.begin(), lm.points.end());
            mesh.points.insert(mesh.points.end(), P.copy_points.begin(), P.copy_points.end());
            mesh.hexes = std::move(P.corners);  // its capacity is nh (pillow_coarse_side's reserve_hexes)
            mesh.hexes.resize(nh);
            level.resize(nh);
            transition.assign(nh, 0);
            std::copy(lm.level.begin(), lm.level.end(), level.begin());
            return;
        }
        {
            std::vector<Index> vertical(static_cast<std::size_t>(ncopy) * 2, invalid_index);
            detail::FlatKeyMap<detail::SideKey> side(nf * 3);
            for (std::size_t fi = 0; fi < nf; ++fi) {
                const Frame& fr = frames[fi];
                auto& id = ids[fi];
                std::uint32_t made = 0;
                for (int i = 0; i < T::num_nodes; ++i) {
                    const TemplateNode& n = T::nodes[i];
                    switch (n.kind) {
                        case TemplateNodeKind::Fine: id[i] = fr.fine[n.a][n.b]; break;
                        case TemplateNodeKind::Copy: id[i] = fr.copy[n.a][n.b]; break;
                        case TemplateNodeKind::Vertical: {
                            Index& slot = vertical[static_cast<std::size_t>(fr.copy[n.a][n.b] - nv) * 2 + n.slot];
                            if (slot == invalid_index) {
                                slot = next++;
                                made |= 1u << i;
                            }
                            id[i] = slot;
                            break;
                        }
                        case TemplateNodeKind::Side: {
                            const auto& e = edge_ends[n.edge];
                            Index ca = fr.copy[e[0][0]][e[0][1]], cb = fr.copy[e[1][0]][e[1][1]];
                            if (ca > cb) std::swap(ca, cb);
                            const Index got = side.insert(detail::SideKey{ca, cb, n.slot, 0}, next);
                            if (got == next) {
                                ++next;
                                made |= 1u << i;
                            }
                            id[i] = got;
                            break;
                        }
                        case TemplateNodeKind::Interior:
                            id[i] = next++;
                            made |= 1u << i;
                            break;
                    }
                }
                created[fi] = made;
            }
        }

    }, 1);
    mesh.points.resize(static_cast<std::size_t>(next));
    parallel_for(nf, opt.threads, [&](std::size_t fi) {
        const Frame& fr = frames[fi];
        const auto& id = ids[fi];
        const auto& p = mesh.points;
        for (std::uint32_t made = created[fi]; made; made &= made - 1) {
            const int i = std::countr_zero(made);
            const TemplateNode& n = T::nodes[i];
            const auto& r = !opt.tuned_template ? n.canonical : opt.octree_table ? n.octree : n.tuned;
            const double fx = 2 * r[0], fy = 2 * r[1];
            const int i0 = fx >= 1 ? 1 : 0, j0 = fy >= 1 ? 1 : 0;
            const double tx = fx - i0, ty = fy - j0;
            const Point B = detail::lerp(detail::lerp(p[fr.fine[i0][j0]], p[fr.fine[i0 + 1][j0]], tx),
                                         detail::lerp(p[fr.fine[i0][j0 + 1]], p[fr.fine[i0 + 1][j0 + 1]], tx), ty);
            const Point Tt = detail::lerp(detail::lerp(p[fr.copy[0][0]], p[fr.copy[1][0]], r[0]),
                                          detail::lerp(p[fr.copy[0][1]], p[fr.copy[1][1]], r[0]), r[1]);
            mesh.points[id[i]] = detail::lerp(B, Tt, r[2]);
        }
        const std::size_t h0 = static_cast<std::size_t>(nleaf) + fi * T::num_hexes;
        for (int j = 0; j < T::num_hexes; ++j) {
            const auto& hx = T::hexes[j];
            Hex& out = mesh.hexes[h0 + j];
            for (int q = 0; q < 8; ++q) out[q] = id[hx[fr.flip ? (q + 4) % 8 : q]];
            level[h0 + j] = A.faces[fi].level;
            transition[h0 + j] = 1;
        }
    }, 1024);
    rep.template_hexes = static_cast<std::int64_t>(A.faces.size()) * T::num_hexes;
    if (opt.smoothing_sweeps > 0) {
        Box domain;
        for (const Point& p : lm.points) domain.extend(p);
        detail::optimise_new_nodes(mesh, nv, domain, opt.smoothing_sweeps, opt.smoothing_threshold);
    }
    mesh.cell_attributes["level"] = std::move(level);
    mesh.cell_attributes["transition"] = std::move(transition);
    detail::box_boundary(mesh, lm, opt.threads);
    rep.time_templates_s += detail::seconds_since(t0);

    rep.pillow_nodes = ncopy;
    rep.hexes_out = mesh.num_hexes();
    rep.vertices_out = mesh.num_points();
    rep.transition_faces = static_cast<std::int64_t>(A.faces.size());
    rep.transition_nodes = static_cast<std::int64_t>(A.nodes.size());
    rep.non_manifold_nodes = 0;
    for (const auto& s : A.interfaces) rep.non_manifold_nodes += s.non_manifold_nodes;
    rep.interfaces = A.interfaces;
    if (opt.compute_quality) detail::fill_quality(mesh, opt, rep);
    return mesh;
}

/// Convenience overload: analysis included (the leaf mesh must already be pairable and pillowable).
inline HexMesh build_two_refinement_mesh(const LeafMesh& lm, const ConformOptions& opt, ConformReport& rep) {
    const detail::LeafIndex ix(lm);
    const TransitionAnalysis A = analyze_transitions(lm, ix, opt.threads);
    for (const auto& s : A.interfaces)
        if (s.unpillowable_nodes) throw Error("conform: leaf mesh has unpillowable transition nodes; use conform_two_refinement(tree)");
    return build_two_refinement_mesh(lm, ix, A, opt, rep);
}

/// The pillow + 2-refinement templates policy.
struct TwoRefinement {
    static constexpr const char* name = "two_refinement";

    template <class TreeT>
    static HexMesh run(TreeT& tree, const ConformOptions& opt, ConformReport& rep) {
        const auto t_all = std::chrono::steady_clock::now();
        rep.policy = name;
        auto t0 = std::chrono::steady_clock::now();
        auto balance = [&] {
            const auto before = static_cast<std::int64_t>(tree.num_leaves());
            tree.balance();
            rep.balance_splits += (static_cast<std::int64_t>(tree.num_leaves()) - before) / 7;
        };
        auto split_handles = [&](const std::vector<std::int32_t>& leaf, const std::vector<Index>& which, std::int64_t& counter) {
            std::vector<std::int32_t> handles;
            handles.reserve(which.size());
            for (Index c : which) handles.push_back(leaf[c]);
            tree.split_leaves(std::span<const std::int32_t>(handles));
            counter += static_cast<std::int64_t>(which.size());
        };
        auto split = [&](const LeafMesh& lm, const std::vector<Index>& which, std::int64_t& counter) {
            split_handles(lm.leaf, which, counter);
        };
        balance();
        LeafCells cells = detail::tree_leaf_cells(tree);
        if (!cells.axis_cubes) {
            LeafMesh lm = tree.leaf_mesh();
            for (int it = 0;; ++it) {
                if (opt.max_iterations > 0 && it >= opt.max_iterations)
                    throw Error("conform_two_refinement: no fixed point of pairing / pillowability after " + std::to_string(it) + " rounds");
                if (it > 0) lm = tree.leaf_mesh();
                {
                // parallelepiped (RD) tree: topological + geometric rules of two_refinement_generic.hpp
                const detail::ParentGroups G(lm);
                std::vector<Index> s = detail::generic_sibling_splits(lm, G);
                if (!s.empty()) {
                    split(lm, s, rep.pairing_splits);
                    balance();
                    ++rep.iterations;
                    continue;
                }
                const auto ta = std::chrono::steady_clock::now();
                detail::GenericAttempt A = detail::build_generic_two_refinement(lm, G, opt);
                if (!A.split.empty()) {
                    rep.time_analysis_s += detail::seconds_since(ta);
                    split(lm, detail::with_siblings(std::move(A.split), G), rep.non_manifold_splits);
                    balance();
                    ++rep.iterations;
                    continue;
                }
                rep.time_templates_s += detail::seconds_since(ta);
                rep.time_prepare_s = detail::seconds_since(t0) - rep.time_analysis_s - rep.time_templates_s;
                rep.leaves = lm.num_leaves();
                HexMesh mesh = std::move(A.mesh);
                rep.template_hexes = A.transition_faces * two_refinement_template::num_hexes;
                rep.pillow_nodes = A.pillow_nodes;
                rep.hexes_out = mesh.num_hexes();
                rep.vertices_out = mesh.num_points();
                rep.transition_faces = A.transition_faces;
                rep.transition_nodes = A.transition_nodes;
                rep.non_manifold_nodes = 0;
                for (const auto& si : A.interfaces) rep.non_manifold_nodes += si.non_manifold_nodes;
                rep.interfaces = std::move(A.interfaces);
                if (opt.compute_quality) detail::fill_quality(mesh, opt, rep);
                rep.time_total_s = detail::seconds_since(t_all);
                return mesh;
            }
            }
        }
        // octree: the closure of detail/refinement_closure.hpp, applied to the tree, to a fixed point (it is
        // reached in one pass; the loop re-checks the result and terminates because every pass that does not
        // return only adds splits, bounded by the full refinement)
        // (the closure works on the leaf cells; the leaf mesh, with its vertex welding, is built once per pass,
        // after the closure's splits are applied)
        detail::BlockGrid grid;
        const detail::BlockOffsets forced = detail::offsets_by_trial(cells, opt);
        for (int it = 0;; ++it) {
            if (opt.max_iterations > 0 && it >= opt.max_iterations)
                throw Error("conform_two_refinement: no fixed point of pairing / pillowability after " + std::to_string(it) + " rounds");
            if (it > 0) cells = detail::tree_leaf_cells(tree);
            {
                detail::BlockOffsets offsets = it == 0 ? forced : detail::BlockOffsets{};
                detail::RefinementClosure C(cells, offsets, opt.threads, opt.shifted_blocks, opt.region_offsets);
                C.lookahead_budget = opt.fix_lookahead_budget;
                C.domain = detail::domain_flags(cells, opt);
                C.run();
                grid = C.block_grid();
                rep.pairing_splits += C.pairing_splits;
                rep.non_manifold_splits += C.non_manifold_splits;
                rep.balance_splits += C.balance_splits;
                if (C.total_splits() > 0) {
                    ++rep.iterations;
                    std::int64_t applied = 0;
                    split_handles(cells.leaf, C.original_splits(), applied);
                    while (C.deeper_splits()) {  // cells the closure made and split again
                        const LeafCells now = detail::tree_leaf_cells(tree);
                        std::vector<Index> more;
                        for (Index c = 0; c < now.num_leaves(); ++c)
                            if (C.is_internal(now.corner[c], now.level[c])) more.push_back(c);
                        if (more.empty()) break;
                        split_handles(now.leaf, more, applied);
                    }
                }
            }
            const LeafMesh lm = tree.leaf_mesh();
            const detail::LeafIndex ix(lm, opt.threads);
            const auto ta = std::chrono::steady_clock::now();
            TransitionAnalysis A = analyze_transitions(lm, ix, opt.threads);
            rep.time_analysis_s += detail::seconds_since(ta);
            bool pillowable = true;
            for (const auto& si : A.interfaces) pillowable = pillowable && si.unpillowable_nodes == 0;
            if (!pillowable) continue;  // not expected: the closure checks every changed node
            rep.time_prepare_s = detail::seconds_since(t0) - rep.time_analysis_s;
            rep.leaves = lm.num_leaves();
            HexMesh mesh = build_two_refinement_mesh(lm, ix, A, opt, rep, nullptr, &grid);
            rep.time_total_s = detail::seconds_since(t_all);
            return mesh;
        }
    }
};

/// Conforming all-hex mesh of an octree by pillowing + 2-refinement templates (refines the tree as needed).
template <class TreeT>
ConformResult conform_two_refinement(TreeT& tree, const ConformOptions& options = {}) {
    return conform<TwoRefinement>(tree, options);
}

/// Splits the given leaf handles once (e.g. the eyes and nose of a uniform tree), then conforms.
template <class TreeT>
ConformResult conform_two_refinement(TreeT& tree, std::span<const std::int32_t> refine_once, const ConformOptions& options = {}) {
    tree.split_leaves(refine_once);
    ConformResult r = conform<TwoRefinement>(tree, options);
    r.report.requested_splits = static_cast<std::int64_t>(refine_once.size());
    return r;
}

HEXGEN_NAMESPACE_END
