// hexgen/boundary/buffer_zone.hpp
// Buffer-zone clearance (paper Sec. 2.3, Fig. 7 a-c): from a conforming hex mesh covering the surface's
// region, keep the "core": the hexes well inside the surface, with a boundary that is a closed 2-manifold.
//
// Input:  a conforming HexMesh (every interior face shared by exactly two hexes, no hanging node), and a
//         surface object with signed_distance(p) (negative inside; e.g. geometry/SurfaceIndex).
// Output: BufferZoneResult { HexMesh core (compacted points, cell_attributes carried over, boundary quads
//         outward), hex_origin / point_origin (index in the input mesh), BufferZoneReport }.
//
// Rules, applied in this order and repeated until nothing changes:
//  1. distance: a vertex v is "near" when signed_distance(v) > -eps_s(v), eps_s(v) = eps_factor *
//     max(size of the hexes sharing v) (size = mean edge length; eps_factor = 1/2 as in the paper).
//     Every hex with a near vertex is deleted (this also deletes every hex outside the surface), and so is
//     a hex whose centroid is outside (a thin hole through the middle of a cell).
//  1b. transitions (clear_transition_rounds > 0, the mesh has a "transition" cell attribute): a kept
//     transition-template hex with a face on the core boundary is deleted, for at most that many rounds,
//     so that no 2-refinement template (irregular, poorly shaped) gets projected onto the surface; where the
//     surface crosses a level change the core boundary then runs along the templates' plain neighbours.
//  2. weak attachment: a hex sharing at most one face with other kept hexes is deleted (it is attached to
//     the rest only by a face, an edge or a vertex; Fig. 7 a, b).
//  3. non-manifold boundary: for every boundary edge used by more than two boundary quads and every
//     boundary vertex whose boundary quads form more than one fan (Fig. 7 c), the kept hexes around that
//     edge / vertex are split into groups connected through faces containing it; the largest group stays
//     (ties: the group with the smallest hex id) and the others are deleted. If they form one group (the
//     empty side is what is pinched) all of them are deleted. With fill_pinches (default) the pinch is
//     instead resolved by putting back the deleted hexes around the edge / vertex when every one of them
//     has all corners inside the surface, no centroid found outside and was not put back before: deleting
//     kept hexes there cuts a hole through a plate one or two cells thick (hook: 3 spurious handles).
//  4. components: face-connected components of fewer than min_component_hexes hexes are deleted (default 8:
//     smaller pieces cannot carry a buffer layer of sensible quality). With keep_components = K > 0 only the
//     K largest components are kept (ties: lowest first hex id), plus any other with at least
//     keep_fraction of the largest one's hexes: a pinched-off fragment of a thin part is dropped while
//     the input's own components survive. The pipeline sets K to the input's number of components.
//  5. tunnels (fill_tunnels, once, after rules 2-4 have converged): for every vertex inside the surface but
//     closer than eps_s (rule 1 deleted its hexes), the deleted hexes around it are put back together when
//     all their corners are inside, no centroid was found outside, and adding them raises the kept solid's
//     Euler characteristic (a near vertex in a plate or bar one to two cells thick cut a hole or a gap
//     the input does not have; the core boundary's characteristic rises by 2 per closed tunnel). Stars
//     whose addition only grows the core (no change) or joins parts are left out; a hole of the input has
//     a corner outside and stays. Stars are tested in vertex order against the current kept set; rules 2-4
//     then run again (they may delete the put-back hexes; rule 5 does not run twice).
//  6. topology restoration (restore_topology, once, after rule 5; off by default): the deleted hexes whose
//     centroid is inside the surface (a vertex's distance ball or a signed distance) are put back and thinned
//     back towards the core (detail/topology_restore.hpp): most outer centroid first, a hex is taken out again
//     when that keeps the homotopy type of the solid. What stays are one-cell bridges through bars and walls
//     thinner than the clearance (the input has material there, the core lost a handle or merged two holes)
//     and patches over holes the clearance cut; rules 2-4 then run again. A wall with no centroid inside it
//     (thinner than the cells) gives no material: finer cells are the only cure there.
// The result is deterministic (no dependence on thread count): every round decides on the whole current
// state, then deletes.
//
// Usage:
//   SurfaceIndex index(surface);
//   BufferZoneResult z = clear_buffer_zone(conformed_mesh, index, {.threads = 2});
//   // z.core.boundary is a closed 2-manifold quad surface, z.report says what was removed and why.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <span>
#include <vector>

#include "../core/hex_mesh.hpp"
#include "../core/parallel.hpp"
#include "../core/progress.hpp"
#include "detail/band_signed_distance.hpp"
#include "detail/hex_adjacency.hpp"
#include "detail/topology_restore.hpp"

HEXGEN_NAMESPACE_BEGIN

struct BufferZoneOptions {
    /// eps_s(v) = eps_factor * max(size of hexes at v). Default 0.5 (paper). Must be >= 0.
    double eps_factor = 0.5;
    /// Face-connected core components with fewer hexes are removed. Default 8.
    Index min_component_hexes = 8;
    /// Keep only the K largest components (0: all). Default 0.
    Index keep_components = 0;
    /// ... plus any component with at least this fraction of the largest one's hexes. Default 0.25.
    double keep_fraction = 0.25;
    /// Rule 1 on transition-template hexes (the mesh has "transition" and "level" cell attributes): the size of
    /// a template hex is at least that of a plain hex of its tree level (the coarse cell it was cut from), so
    /// the vertices of a template take the clearance of the coarse cell. Template hexes are thin (the pillow is
    /// half a coarse edge deep, split in up to three layers); with their own mean edge the template column
    /// where a level change crosses the surface kept vertices the fine and coarse cells beside it lost, and
    /// stuck out of the core boundary as a fin whose side faces the projection folds. Default true.
    bool transition_level_size = true;
    /// Rounds of rule 1b (transition templates on the core boundary are deleted). Default 0 (off: measured
    /// on bunny with a one-level-finer thin part, the stepped core boundary folds more buffer hexes: 364
    /// instead of 102, 182 inverted after smoothing instead of 3).
    int clear_transition_rounds = 0;
    /// Rule 5: put back deleted all-inside hexes whose deletion cut a tunnel the input does not have.
    /// Default true.
    bool fill_tunnels = true;
    /// Rule 3: resolve a pinch by putting back the deleted hexes around it when they all have their
    /// corners inside the surface and no centroid outside (each hex at most once), instead of deleting
    /// kept hexes (which in a plate one or two cells thick cuts a hole the input does not have). Default true.
    bool fill_pinches = true;
    /// Rule 6: topology restoration (off by default; the pipeline's topology retry turns it on when the core's
    /// boundary differs from the input's). Default false.
    bool restore_topology = false;
    /// Rule 6: at most this many thinning passes. Default 64.
    int restore_passes = 64;
    /// Safety cap on cleanup rounds (each round removes at least one hex). Default 10000.
    int max_rounds = 10000;
    /// Threads for the distance queries (<= 0: all hardware threads). Default 1.
    int threads = 1;
    /// Progress callback (stage name "buffer_zone").
    Progress progress{};
};

struct BufferZoneReport {
    Index input_hexes = 0;
    Index removed_near = 0;          ///< rule 1: outside or closer than eps_s
    Index removed_transition = 0;    ///< rule 1b: transition templates on the core boundary
    Index removed_weak = 0;          ///< rule 2: attached by <= 1 face
    Index removed_non_manifold = 0;  ///< rule 3
    Index removed_small = 0;         ///< rule 4: tiny or surplus components
    Index filled_pinches = 0;        ///< rule 3: empty inside hexes put back to resolve a pinch
    Index filled_tunnels = 0;        ///< rule 5: deleted hexes put back to close a spurious tunnel
    Index restore_candidates = 0;    ///< rule 6: deleted hexes with their centroid inside the surface
    Index restored = 0;              ///< rule 6: of those, put back by the thinning (bridges, patches)
    Index restored_kept = 0;         ///< rule 6: of those, still in the core at the end
    int rounds = 0;                  ///< cleanup rounds run
    Index components = 0;            ///< face-connected components of the core
    Index core_hexes = 0;
    Index boundary_quads = 0;
};

struct BufferZoneResult {
    HexMesh core;
    std::vector<Index> hex_origin;    ///< core hex -> input hex
    std::vector<Index> point_origin;  ///< core point -> input point
    BufferZoneReport report;
};

namespace detail {

struct BoundaryFace {
    Index hex;
    int face;
};

/// Boundary faces of the kept set, in (hex, face) order.
inline std::vector<BoundaryFace> kept_boundary(const HexMesh& m, const std::vector<Index>& nb, const std::vector<std::uint8_t>& keep) {
    std::vector<BoundaryFace> r;
    for (Index h = 0; h < m.num_hexes(); ++h) {
        if (!keep[h]) continue;
        for (int f = 0; f < 6; ++f) {
            const Index g = nb[6 * h + f];
            if (g == invalid_index || !keep[g]) r.push_back({h, f});
        }
    }
    return r;
}

/// Groups `kept` hexes (ascending ids) through faces that contain all of `verts`; marks for deletion
/// all but the largest group (or all when there is one group).
inline void resolve_pinch(const HexMesh& m, const std::vector<Index>& nb, const std::vector<Index>& kept,
                          std::span<const Index> verts, std::vector<std::uint8_t>& kill, SmallUnionFind& uf) {
    const int n = static_cast<int>(kept.size());
    if (n == 0) return;
    uf.reset(n);
    for (int i = 0; i < n; ++i) {
        const Index h = kept[i];
        for (int f = 0; f < 6; ++f) {
            const Quad q = m.face(h, f);
            bool has_all = true;
            for (Index v : verts) has_all = has_all && std::find(q.begin(), q.end(), v) != q.end();
            if (!has_all) continue;
            const Index g = nb[6 * h + f];
            if (g == invalid_index) continue;
            auto it = std::lower_bound(kept.begin(), kept.end(), g);
            if (it != kept.end() && *it == g) uf.unite(i, static_cast<int>(it - kept.begin()));
        }
    }
    std::vector<int> size(n, 0);
    for (int i = 0; i < n; ++i) ++size[uf.find(i)];
    int best = -1, groups = 0;
    for (int i = 0; i < n; ++i)
        if (size[i] > 0) {
            ++groups;
            if (best < 0 || size[i] > size[best]) best = i;
        }
    for (int i = 0; i < n; ++i)
        if (groups == 1 || uf.find(i) != best) kill[kept[i]] = 1;
}

/// Change of the kept solid's Euler characteristic V - E + F - H when the hexes `add` (not kept, distinct)
/// are added: the sum of (-1)^dim over the corners, edges, faces and hexes of `add` that no kept hex has.
inline std::int64_t added_euler(const HexMesh& m, const VertexHexes& vh, const std::vector<Index>& nb,
                                const std::vector<std::uint8_t>& keep, std::span<const Index> add,
                                std::vector<std::uint64_t>& scratch) {
    auto in_add = [&](Index g) { return std::find(add.begin(), add.end(), g) != add.end(); };
    auto kept_at = [&](Index a, Index b) {  // a kept hex has corner a (and b, when b != invalid_index)
        for (Index g : vh.of(a))
            if (keep[g] && (b == invalid_index || hex_has(m.hexes[g], b))) return true;
        return false;
    };
    std::int64_t d = -static_cast<std::int64_t>(add.size());
    scratch.clear();
    for (Index h : add) {
        const Hex& H = m.hexes[h];
        for (int f = 0; f < 6; ++f) {
            const Index g = nb[6 * h + f];
            if (g != invalid_index && (keep[g] || (in_add(g) && g < h))) continue;
            ++d;
        }
        for (const auto& e : hex_topology::edges) {
            const auto a = static_cast<std::uint32_t>(H[e[0]]), b = static_cast<std::uint32_t>(H[e[1]]);
            if (!kept_at(H[e[0]], H[e[1]])) scratch.push_back((std::uint64_t(std::min(a, b)) << 32) | std::max(a, b));
        }
        for (Index v : H)
            if (!kept_at(v, invalid_index)) scratch.push_back((std::uint64_t(v) << 32) | std::uint64_t(v));
    }
    std::sort(scratch.begin(), scratch.end());
    scratch.erase(std::unique(scratch.begin(), scratch.end()), scratch.end());
    for (std::uint64_t k : scratch) d += ((k >> 32) == (k & 0xffffffffu)) ? 1 : -1;  // corner +1, edge -1
    return d;
}

/// BufferZoneOptions::transition_level_size: a transition-template hex gets at least the largest size of the
/// plain (non-template) hexes of its level; levels without plain hexes are left as they are.
inline void transition_sizes_from_level(const HexMesh& m, std::vector<double>& size) {
    const auto t = m.cell_attributes.find("transition");
    const auto l = m.cell_attributes.find("level");
    const std::size_t nh = size.size();
    if (t == m.cell_attributes.end() || l == m.cell_attributes.end() || t->second.size() != nh || l->second.size() != nh) return;
    std::vector<double> plain;  // per level: largest plain hex size
    for (std::size_t h = 0; h < nh; ++h) {
        if (t->second[h] != 0 || l->second[h] < 0) continue;
        const auto lev = static_cast<std::size_t>(l->second[h]);
        if (lev >= plain.size()) plain.resize(lev + 1, 0.0);
        plain[lev] = std::max(plain[lev], size[h]);
    }
    for (std::size_t h = 0; h < nh; ++h) {
        if (t->second[h] == 0 || l->second[h] < 0) continue;
        const auto lev = static_cast<std::size_t>(l->second[h]);
        if (lev < plain.size()) size[h] = std::max(size[h], plain[lev]);
    }
}

}  // namespace detail

/// Buffer-zone clearance of a conforming hex mesh against a surface (see the header comment).
template <class Surface>
BufferZoneResult clear_buffer_zone(const HexMesh& mesh, const Surface& surface, const BufferZoneOptions& opt = {}) {
    using namespace detail;
    if (!(opt.eps_factor >= 0)) throw Error("buffer zone: eps_factor must be >= 0");
    BufferZoneResult res;
    auto& rep = res.report;
    const Index nh = mesh.num_hexes();
    const std::size_t np = mesh.points.size();
    rep.input_hexes = nh;
    opt.progress.report("buffer_zone", 0.0);

    const VertexHexes vh = vertex_hexes(mesh, opt.threads);
    const std::vector<Index> nb = face_neighbors(mesh, vh, opt.threads);
    std::vector<double> size(nh);
    parallel_for(nh, opt.threads, [&](std::size_t h) { size[h] = hex_size(mesh, static_cast<Index>(h)); });
    if (opt.transition_level_size) detail::transition_sizes_from_level(mesh, size);

    // rule 1: distances of the vertices; the rules compare them with eps_s(v) and the distances to the
    // centroids of v's hexes and use only the sign beyond those: exact within a band over both, the sign
    // beyond it (detail/band_signed_distance.hpp)
    std::vector<double> dist(np);
    {
        std::vector<double> min_band(np);
        parallel_for(np, opt.threads, [&](std::size_t v) {
            double s = 0;
            for (Index h : vh.of(static_cast<Index>(v))) s = std::max(s, size[h]);
            min_band[v] = 2.0 * opt.eps_factor * s;
        }, 4096);
        band_signed_distances(mesh, surface, vh, std::span<const double>(min_band), std::span<double>(dist), opt.threads);
    }
    opt.progress.report("buffer_zone", 0.5);
    std::vector<std::uint8_t> near(np, 0);
    parallel_for(np, opt.threads, [&](std::size_t v) {
        double s = 0;
        for (Index h : vh.of(static_cast<Index>(v))) s = std::max(s, size[h]);
        near[v] = !(dist[v] < -opt.eps_factor * s);  // NaN counts as near
    });
    std::vector<std::uint8_t> keep(nh, 0);
    std::vector<Index> need_centre;
    std::vector<std::uint8_t> centre_out(nh, 0);  // deleted because the centroid is outside
    {
        std::vector<std::uint8_t> uncertain(nh, 0);
        parallel_for(nh, opt.threads, [&](std::size_t hh) {
            const Index h = static_cast<Index>(hh);
            bool ok = true, certified = false;
            const Point c = hex_centroid(mesh, h);
            for (Index v : mesh.hexes[h]) {
                ok = ok && !near[v];
                // the ball of radius |d(v)| around an inside vertex is inside: it certifies the centroid
                certified = certified || (-dist[v] > (mesh.points[v] - c).norm());
            }
            keep[h] = ok;
            uncertain[h] = ok && !certified;
        }, 4096);
        for (Index h = 0; h < nh; ++h)
            if (uncertain[h]) need_centre.push_back(h);
    }
    if (!need_centre.empty()) {
        std::vector<Point> cs(need_centre.size());
        for (std::size_t i = 0; i < cs.size(); ++i) cs[i] = hex_centroid(mesh, need_centre[i]);
        std::vector<double> dc(cs.size());
        signed_distances(surface, std::span<const Point>(cs), std::span<double>(dc), opt.threads);
        for (std::size_t i = 0; i < cs.size(); ++i)
            if (!(dc[i] < 0)) keep[need_centre[i]] = 0, centre_out[need_centre[i]] = 1;
    }
    for (Index h = 0; h < nh; ++h) rep.removed_near += !keep[h];

    // rules 2-4, repeated
    std::vector<std::uint8_t> kill(nh, 0);
    std::vector<Index> kept_here, empty_here;
    std::vector<std::uint8_t> grow(nh, 0);  // rule 3 fill: 1 = put back this round, 2 = was put back
    SmallUnionFind uf;
    std::vector<std::uint64_t> edge_keys;
    std::vector<std::pair<Index, Index>> vq;  // (vertex, boundary quad)
    std::vector<std::uint8_t> bad_vertex(np, 0);
    const std::vector<std::int32_t>* transition = nullptr;
    if (auto it = mesh.cell_attributes.find("transition"); it != mesh.cell_attributes.end() && it->second.size() == static_cast<std::size_t>(nh))
        transition = &it->second;
    int transition_rounds = 0;
    bool tunnels_filled = false;
    bool restored = false;
    std::vector<std::uint8_t> restored_hex(opt.restore_topology ? nh : 0, 0);
    for (;;) {
        if (++rep.rounds > opt.max_rounds) throw Error("buffer zone: cleanup did not converge");
        opt.progress.report("buffer_zone", 0.5 + 0.5 * (1.0 - 1.0 / (1 + rep.rounds)));
        // rule 2
        Index weak = 0;
        for (Index h = 0; h < nh; ++h) {
            if (!keep[h]) continue;
            int k = 0;
            for (int f = 0; f < 6; ++f) {
                const Index g = nb[6 * h + f];
                k += (g != invalid_index && keep[g]);
            }
            if (k <= 1) kill[h] = 1;
        }
        for (Index h = 0; h < nh; ++h)
            if (kill[h]) {
                keep[h] = 0;
                kill[h] = 0;
                ++weak;
            }
        rep.removed_weak += weak;
        if (weak) continue;

        // rule 1b
        if (transition != nullptr && transition_rounds < opt.clear_transition_rounds) {
            Index cleared = 0;
            for (Index h = 0; h < nh; ++h) {
                if (!keep[h] || (*transition)[h] == 0) continue;
                for (int f = 0; f < 6; ++f) {
                    const Index g = nb[6 * h + f];
                    if (g == invalid_index || !keep[g]) {
                        kill[h] = 1;
                        break;
                    }
                }
            }
            for (Index h = 0; h < nh; ++h)
                if (kill[h]) {
                    keep[h] = 0;
                    kill[h] = 0;
                    ++cleared;
                }
            ++transition_rounds;
            rep.removed_transition += cleared;
            if (cleared) continue;
            transition_rounds = opt.clear_transition_rounds;  // none left on the boundary: done with rule 1b
        }

        // rule 3
        const auto bf = kept_boundary(mesh, nb, keep);
        edge_keys.clear();
        vq.clear();
        for (std::size_t i = 0; i < bf.size(); ++i) {
            const Quad q = mesh.face(bf[i].hex, bf[i].face);
            for (int k = 0; k < 4; ++k) {
                const std::uint32_t a = static_cast<std::uint32_t>(q[k]), b = static_cast<std::uint32_t>(q[(k + 1) % 4]);
                edge_keys.push_back((std::uint64_t(std::min(a, b)) << 32) | std::max(a, b));
                vq.emplace_back(q[k], static_cast<Index>(i));
            }
        }
        std::sort(edge_keys.begin(), edge_keys.end());
        std::sort(vq.begin(), vq.end());
        bool changed = false;
        Index pinched = 0;
        // rule 3 fill: the empty hexes at the pinch are put back instead when all of them may be
        auto fill_pinch = [&] {
            if (!opt.fill_pinches || empty_here.empty()) return false;
            for (Index h : empty_here) {
                if (grow[h] != 0 || centre_out[h]) return false;
                for (Index w : mesh.hexes[h])
                    if (!(dist[w] < 0)) return false;
            }
            for (Index h : empty_here) grow[h] = 1;
            return true;
        };
        for (std::size_t i = 0; i < edge_keys.size();) {
            std::size_t j = i;
            while (j < edge_keys.size() && edge_keys[j] == edge_keys[i]) ++j;
            if (j - i > 2) {
                const Index e[2] = {static_cast<Index>(edge_keys[i] >> 32), static_cast<Index>(edge_keys[i] & 0xffffffffu)};
                bad_vertex[e[0]] = bad_vertex[e[1]] = 1;  // handled by the edge, not again by the vertex
                kept_here.clear();
                empty_here.clear();
                for (Index h : vh.of(e[0]))
                    if (hex_has(mesh.hexes[h], e[1])) (keep[h] ? kept_here : empty_here).push_back(h);
                if (!fill_pinch()) resolve_pinch(mesh, nb, kept_here, std::span<const Index>(e, 2), kill, uf);
                ++pinched;
            }
            i = j;
        }
        for (std::size_t i = 0; i < vq.size();) {
            std::size_t j = i;
            const Index v = vq[i].first;
            while (j < vq.size() && vq[j].first == v) ++j;
            if (!bad_vertex[v] && j - i > 1) {
                // fans: quads at v linked when they share an edge (v, w)
                const int n = static_cast<int>(j - i);
                uf.reset(n);
                std::vector<std::array<Index, 2>> w(n);
                for (int a = 0; a < n; ++a) {
                    const BoundaryFace& b = bf[vq[i + a].second];
                    const Quad q = mesh.face(b.hex, b.face);
                    const int k = static_cast<int>(std::find(q.begin(), q.end(), v) - q.begin());
                    w[a] = {q[(k + 1) % 4], q[(k + 3) % 4]};
                }
                for (int a = 0; a < n; ++a)
                    for (int b = a + 1; b < n; ++b)
                        if (w[a][0] == w[b][0] || w[a][0] == w[b][1] || w[a][1] == w[b][0] || w[a][1] == w[b][1]) uf.unite(a, b);
                int fans = 0;
                for (int a = 0; a < n; ++a) fans += uf.find(a) == a;
                if (fans > 1) {
                    kept_here.clear();
                    empty_here.clear();
                    for (Index h : vh.of(v)) (keep[h] ? kept_here : empty_here).push_back(h);
                    const Index vv[1] = {v};
                    if (!fill_pinch()) resolve_pinch(mesh, nb, kept_here, std::span<const Index>(vv, 1), kill, uf);
                    ++pinched;
                }
            }
            i = j;
        }
        for (const auto& [v, q] : vq) bad_vertex[v] = 0;
        for (Index h = 0; h < nh; ++h)
            if (kill[h]) {
                keep[h] = 0;
                kill[h] = 0;
                ++rep.removed_non_manifold;
                changed = true;
            } else if (grow[h] == 1) {
                keep[h] = 1;
                grow[h] = 2;  // never again
                ++rep.filled_pinches;
                changed = true;
            }
        HEXGEN_ASSERT(changed || pinched == 0, "a non-manifold configuration was found but nothing was deleted");
        if (changed) continue;

        // rule 4: components
        std::vector<Index> comp(nh, invalid_index), stack;
        std::vector<std::vector<Index>> comps;
        Index small = 0;
        for (Index s0 = 0; s0 < nh; ++s0) {
            if (!keep[s0] || comp[s0] != invalid_index) continue;
            std::vector<Index> members;
            stack.assign(1, s0);
            comp[s0] = static_cast<Index>(comps.size());
            while (!stack.empty()) {
                const Index h = stack.back();
                stack.pop_back();
                members.push_back(h);
                for (int f = 0; f < 6; ++f) {
                    const Index g = nb[6 * h + f];
                    if (g != invalid_index && keep[g] && comp[g] == invalid_index) {
                        comp[g] = comp[s0];
                        stack.push_back(g);
                    }
                }
            }
            comps.push_back(std::move(members));
        }
        std::vector<std::size_t> order(comps.size());
        std::iota(order.begin(), order.end(), std::size_t{0});
        std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return comps[a].size() > comps[b].size(); });
        const std::size_t largest = comps.empty() ? 0 : comps[order[0]].size();
        Index ncomp = 0;
        for (std::size_t r = 0; r < order.size(); ++r) {
            const auto& members = comps[order[r]];
            const bool big_enough = static_cast<Index>(members.size()) >= opt.min_component_hexes;
            const bool ranked = opt.keep_components <= 0 || static_cast<Index>(r) < opt.keep_components ||
                                members.size() >= opt.keep_fraction * largest;
            if (big_enough && ranked) {
                ++ncomp;
                continue;
            }
            for (Index h : members) keep[h] = 0;
            small += static_cast<Index>(members.size());
        }
        rep.removed_small += small;
        rep.components = ncomp;
        if (small) continue;

        // rule 5: once
        if (opt.fill_tunnels && !tunnels_filled) {
            tunnels_filled = true;
            Index filled = 0;
            std::vector<Index> star;
            std::vector<std::uint64_t> scratch;
            for (std::size_t v = 0; v < np; ++v) {
                if (!near[v] || !(dist[v] < 0)) continue;  // a near vertex inside the surface
                star.clear();
                bool all_in = true;
                for (Index h : vh.of(static_cast<Index>(v))) {
                    if (keep[h]) continue;
                    bool in = !centre_out[h];
                    for (Index w : mesh.hexes[h]) in = in && dist[w] < 0;
                    if (!in) {
                        all_in = false;
                        break;
                    }
                    star.push_back(h);
                }
                if (!all_in || star.empty()) continue;
                if (added_euler(mesh, vh, nb, keep, star, scratch) <= 0) continue;
                for (Index h : star) keep[h] = 1;
                filled += static_cast<Index>(star.size());
            }
            rep.filled_tunnels = filled;
            if (filled) continue;
        }

        // rule 6: once
        if (opt.restore_topology && !restored) {
            restored = true;
            // the candidates: deleted hexes whose centroid is inside (certified by a vertex's distance ball, or
            // measured); the solid they and the core stand for is thinned back to the core, most outer first
            std::vector<Index> cand, measure;
            std::vector<double> cd(nh, 0.0);
            for (Index h = 0; h < nh; ++h) {
                if (keep[h] || centre_out[h]) continue;
                const Point c = hex_centroid(mesh, h);
                int sign = 0;
                for (Index v : mesh.hexes[h])
                    if (std::abs(dist[v]) > (mesh.points[v] - c).norm()) sign = dist[v] < 0 ? -1 : 1;
                if (sign > 0) continue;
                measure.push_back(h);
            }
            {
                std::vector<Point> cs(measure.size());
                for (std::size_t i = 0; i < cs.size(); ++i) cs[i] = hex_centroid(mesh, measure[i]);
                std::vector<double> dc(cs.size());
                signed_distances(surface, std::span<const Point>(cs), std::span<double>(dc), opt.threads);
                for (std::size_t i = 0; i < cs.size(); ++i)
                    if (dc[i] < 0) cand.push_back(measure[i]), cd[measure[i]] = dc[i];
            }
            rep.restore_candidates = static_cast<Index>(cand.size());
            std::stable_sort(cand.begin(), cand.end(), [&](Index a, Index b) { return cd[a] > cd[b]; });
            std::vector<std::uint8_t> in = keep;
            for (Index h : cand) in[h] = 1;
            thin_to_anchor(mesh, vh, nb, in, keep, std::span<const Index>(cand), opt.restore_passes);
            Index put = 0;
            for (Index h : cand)
                if (in[h]) {
                    keep[h] = 1;
                    restored_hex[h] = 1;
                    ++put;
                }
            rep.restored = put;
            if (put) continue;
        }
        break;
    }
    if (opt.restore_topology)
        for (Index h = 0; h < nh; ++h) rep.restored_kept += keep[h] && restored_hex[h];

    // compact
    std::vector<Index> new_point(np, invalid_index), new_hex(nh, invalid_index);
    HexMesh& core = res.core;
    {
        std::size_t kept_hexes = 0;
        for (Index h = 0; h < nh; ++h) kept_hexes += keep[h] != 0;
        res.hex_origin.reserve(kept_hexes);
        core.hexes.reserve(kept_hexes);
        const std::size_t point_guess = std::min(np, kept_hexes + kept_hexes / 4 + 64);  // about one point per hex
        res.point_origin.reserve(point_guess);
        core.points.reserve(point_guess);
    }
    for (Index h = 0; h < nh; ++h) {
        if (!keep[h]) continue;
        new_hex[h] = static_cast<Index>(res.hex_origin.size());
        res.hex_origin.push_back(h);
        Hex H = mesh.hexes[h];
        for (Index& v : H) {
            if (new_point[v] == invalid_index) {
                new_point[v] = static_cast<Index>(res.point_origin.size());
                res.point_origin.push_back(v);
                core.points.push_back(mesh.points[v]);
            }
            v = new_point[v];
        }
        core.hexes.push_back(H);
    }
    for (const auto& [name, values] : mesh.cell_attributes) {
        if (values.size() != mesh.hexes.size()) continue;
        auto& out = core.cell_attributes[name];
        out.reserve(res.hex_origin.size());
        for (Index h : res.hex_origin) out.push_back(values[h]);
    }
    for (const auto& b : kept_boundary(mesh, nb, keep))
        core.boundary.push_back({core.face(new_hex[b.hex], b.face), new_hex[b.hex], static_cast<std::int8_t>(b.face), 0});
    rep.core_hexes = core.num_hexes();
    rep.boundary_quads = static_cast<Index>(core.boundary.size());
    opt.progress.report("buffer_zone", 1.0);
    return res;
}

HEXGEN_NAMESPACE_END
