// hexgen/geometry/surface_diagnostics.hpp
// diagnose_surface: what is wrong (or right) with a triangle surface before meshing it.
//
// Input: a SurfaceMesh (any soup of triangles) and options. Output: SurfaceDiagnostics with counts,
// bounding box, unreferenced / duplicate vertices, degenerate and duplicate triangles, edge topology
// (boundary edges and loops, non-manifold edges, inconsistently oriented edges), non-manifold vertices,
// connected components (faces connected through shared vertices) with Euler characteristic and genus of
// the closed manifold ones, signed volume and orientation, and (optionally, with a work cap) the number
// of self-intersecting triangle pairs. All topology is by vertex index (no welding); weld first (STL is
// welded on read) when positions should count. Also to_json() and a one-paragraph summary_text().
//
// Definitions (they match ../shared/data/README.md):
//   edge = unordered vertex pair of a triangle; boundary edge: 1 face; non-manifold edge: > 2 faces;
//   inconsistent edge: 2 faces that traverse it in the same direction;
//   non-manifold vertex: its incident triangles, joined across shared edges at the vertex, form more than
//   one fan; closed = no boundary and no non-manifold edge; manifold = no non-manifold edge or vertex;
//   boundary loops = connected pieces of the graph of boundary edges;
//   genus of a closed manifold component = (2 - (V - E + F)) / 2;
//   orientation: inconsistent when any inconsistent edge, else for closed meshes the sign of the signed
//   volume (outward > 0, inward < 0), else open (consistent but no inside);
//   self-intersecting pair: two triangles sharing no vertex index where an edge of one crosses the
//   interior of the other (floating-point orientation tests with a long-double fallback near zero;
//   coplanar and touching contacts are not counted, so the count is a lower bound).
// Triangles with a repeated index (degenerate), an index out of range or a non-finite corner are left out
// of the edge topology, components and self-intersection search.
#pragma once
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <string>
#include <vector>

#include "../core/parallel.hpp"
#include "../core/surface_mesh.hpp"

HEXGEN_NAMESPACE_BEGIN

/// Orientation of a surface as a whole.
enum class SurfaceOrientation {
    outward,       ///< closed, consistent, positive signed volume
    inward,        ///< closed, consistent, negative signed volume
    inconsistent,  ///< some edge is traversed in the same direction by its two faces
    open,          ///< consistent but not closed (no inside to point to)
    undetermined,  ///< closed and consistent with zero signed volume, or no triangles
};

inline const char* to_string(SurfaceOrientation o) {
    switch (o) {
        case SurfaceOrientation::outward: return "outward";
        case SurfaceOrientation::inward: return "inward";
        case SurfaceOrientation::inconsistent: return "inconsistent";
        case SurfaceOrientation::open: return "open";
        default: return "undetermined";
    }
}

/// One connected component (triangles connected through shared vertices).
struct ComponentDiagnostics {
    Index num_triangles = 0;
    Index num_vertices = 0;           ///< vertices referenced by the component
    Index num_edges = 0;
    Index num_boundary_edges = 0;
    Index num_nonmanifold_edges = 0;
    Index num_nonmanifold_vertices = 0;
    std::int64_t euler_characteristic = 0;  ///< V - E + F
    bool closed = false;
    bool manifold = false;
    int genus = -1;                   ///< (2 - chi) / 2 for closed manifold components, else -1
    double signed_volume = 0.0;       ///< meaningful when closed and consistently oriented
};

/// Options of diagnose_surface.
struct SurfaceDiagnosticsOptions {
    /// Look for self-intersecting triangle pairs (uniform grid + orientation tests).
    bool self_intersections = true;
    /// Cap on the work of that search: the number of candidate pairs tested plus grid entries. When it
    /// would be exceeded the search stops and self_intersections_computed is false.
    std::int64_t max_intersection_work = 40'000'000;
    /// Threads for the self-intersection search (<= 0: all hardware threads). Results do not depend on it.
    int threads = 1;
    /// Keep up to this many self-intersecting pairs (triangle ids) in the result.
    std::size_t max_reported_pairs = 100;
};

/// Everything diagnose_surface finds.
struct SurfaceDiagnostics {
    Index num_points = 0;
    Index num_triangles = 0;
    Index num_referenced_points = 0;     ///< points used by at least one triangle
    Index num_unreferenced_points = 0;
    Index num_duplicate_points = 0;      ///< points whose position equals an earlier point's
    Index num_degenerate_triangles = 0;  ///< repeated index or exactly zero area
    Index num_duplicate_triangles = 0;   ///< same vertex set as an earlier triangle (any order)
    Index num_invalid_indices = 0;       ///< triangles with a corner out of [0, num_points) (left out)
    Index num_nonfinite_points = 0;      ///< points with a NaN/Inf coordinate (their triangles are left out)

    Box bounding_box;                    ///< of the referenced points
    double bbox_diagonal = 0.0;

    Index num_edges = 0;
    Index num_boundary_edges = 0;
    Index num_boundary_loops = 0;
    Index num_nonmanifold_edges = 0;
    Index num_nonmanifold_vertices = 0;
    Index num_inconsistent_edges = 0;

    bool closed = false;                 ///< no boundary edge and no non-manifold edge
    bool manifold = false;               ///< no non-manifold edge or vertex
    bool consistently_oriented = false;  ///< no inconsistent edge

    Index num_components = 0;
    std::vector<ComponentDiagnostics> components;  ///< by first triangle of each component
    std::int64_t euler_characteristic = 0;         ///< V (referenced) - E + F over the whole mesh
    int genus = -1;                     ///< sum over components when all are closed manifold, else -1

    double signed_volume = 0.0;
    SurfaceOrientation orientation = SurfaceOrientation::undetermined;

    bool self_intersections_computed = false;  ///< false when disabled or the work cap was hit
    Index num_self_intersecting_pairs = 0;     ///< lower bound (see header comment)
    std::vector<std::array<Index, 2>> self_intersecting_pairs;  ///< first max_reported_pairs, sorted
};

namespace detail {

struct DiagUnionFind {
    std::vector<Index> parent;
    explicit DiagUnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), Index{0}); }
    Index find(Index x) {
        while (parent[x] != x) {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        return x;
    }
    void unite(Index a, Index b) {
        a = find(a);
        b = find(b);
        if (a == b) return;
        if (a < b) std::swap(a, b);
        parent[a] = b;  // smaller id is the root: deterministic
    }
};

// orientation of d relative to the plane (a, b, c): sign of det[a-d, b-d, c-d]; 0 when too close to call
inline int diag_orient3d(const Point& a, const Point& b, const Point& c, const Point& d) {
    const double adx = a.x() - d.x(), ady = a.y() - d.y(), adz = a.z() - d.z();
    const double bdx = b.x() - d.x(), bdy = b.y() - d.y(), bdz = b.z() - d.z();
    const double cdx = c.x() - d.x(), cdy = c.y() - d.y(), cdz = c.z() - d.z();
    const double t1 = bdx * cdy - bdy * cdx, t2 = cdx * ady - cdy * adx, t3 = adx * bdy - ady * bdx;
    const double det = adz * t1 + bdz * t2 + cdz * t3;
    const double perm = (std::abs(bdx * cdy) + std::abs(bdy * cdx)) * std::abs(adz) +
                        (std::abs(cdx * ady) + std::abs(cdy * adx)) * std::abs(bdz) +
                        (std::abs(adx * bdy) + std::abs(ady * bdx)) * std::abs(cdz);
    const double bound = 7.771561172376103e-16 * perm;  // Shewchuk's o3derrboundA
    if (det > bound) return 1;
    if (det < -bound) return -1;
    // near zero: redo in extended precision from the original coordinates
    using L = long double;
    const L Adx = L(a.x()) - L(d.x()), Ady = L(a.y()) - L(d.y()), Adz = L(a.z()) - L(d.z());
    const L Bdx = L(b.x()) - L(d.x()), Bdy = L(b.y()) - L(d.y()), Bdz = L(b.z()) - L(d.z());
    const L Cdx = L(c.x()) - L(d.x()), Cdy = L(c.y()) - L(d.y()), Cdz = L(c.z()) - L(d.z());
    const L D = Adz * (Bdx * Cdy - Bdy * Cdx) + Bdz * (Cdx * Ady - Cdy * Adx) + Cdz * (Adx * Bdy - Ady * Bdx);
    const L lbound = L(perm) * L(4.0 * 1.0842021724855044e-19);  // a few ulps of long double
    if (D > lbound) return 1;
    if (D < -lbound) return -1;
    return 0;
}

// true when the interiors of triangles (a0,a1,a2) and (b0,b1,b2) cross (no shared vertex assumed)
inline bool diag_triangles_cross(const Point* A[3], const Point* B[3]) {
    int sb[3], sa[3];
    for (int k = 0; k < 3; ++k) sb[k] = diag_orient3d(*A[0], *A[1], *A[2], *B[k]);
    if ((sb[0] > 0 && sb[1] > 0 && sb[2] > 0) || (sb[0] < 0 && sb[1] < 0 && sb[2] < 0)) return false;
    if (sb[0] == 0 && sb[1] == 0 && sb[2] == 0) return false;  // coplanar: not tested
    for (int k = 0; k < 3; ++k) sa[k] = diag_orient3d(*B[0], *B[1], *B[2], *A[k]);
    if ((sa[0] > 0 && sa[1] > 0 && sa[2] > 0) || (sa[0] < 0 && sa[1] < 0 && sa[2] < 0)) return false;
    // edge (s, t) of one triangle properly crosses the other triangle T
    auto edge_crosses = [](const Point& s, const Point& t, const Point* T[3]) {
        const int o0 = diag_orient3d(s, t, *T[0], *T[1]);
        if (o0 == 0) return false;
        const int o1 = diag_orient3d(s, t, *T[1], *T[2]);
        if (o1 != o0) return false;
        const int o2 = diag_orient3d(s, t, *T[2], *T[0]);
        return o2 == o0;
    };
    for (int k = 0; k < 3; ++k) {
        const int i = k, j = (k + 1) % 3;
        if (sb[i] * sb[j] < 0 && edge_crosses(*B[i], *B[j], A)) return true;
        if (sa[i] * sa[j] < 0 && edge_crosses(*A[i], *A[j], B)) return true;
    }
    return false;
}

struct SelfIntersectionResult {
    bool computed = false;
    Index count = 0;
    std::vector<std::array<Index, 2>> pairs;
};

inline SelfIntersectionResult diag_self_intersections(const SurfaceMesh& m, const std::vector<char>& skip,
                                                      const SurfaceDiagnosticsOptions& opt) {
    SelfIntersectionResult res;
    const std::size_t nt = m.triangles.size();
    std::vector<Index> tris;
    tris.reserve(nt);
    for (std::size_t t = 0; t < nt; ++t)
        if (!skip[t]) tris.push_back(static_cast<Index>(t));
    if (tris.size() < 2) {
        res.computed = true;
        return res;
    }
    Box box;
    std::vector<Box> tb(nt);
    double mean_extent = 0.0;
    for (Index t : tris) {
        Box b;
        for (Index v : m.triangles[t]) b.extend(m.points[v]);
        tb[t] = b;
        box.extend(b.lo);
        box.extend(b.hi);
        mean_extent += (b.hi - b.lo).maxCoeff();
    }
    mean_extent /= static_cast<double>(tris.size());
    const Vec3 ext = (box.hi - box.lo).cwiseMax(Vec3::Constant(1e-300));
    if (!ext.allFinite() || !std::isfinite(mean_extent)) return res;  // coordinates too large for a grid
    double h = std::max(mean_extent, 1e-300);
    // at most ~2 cells per triangle
    auto cells_for = [&](double hh) {
        double c = 1.0;
        for (int k = 0; k < 3; ++k) c *= std::floor(ext[k] / hh) + 1.0;
        return c;
    };
    while (cells_for(h) > 2.0 * static_cast<double>(tris.size()) + 8.0) h *= 1.25;
    int dim[3];
    for (int k = 0; k < 3; ++k) dim[k] = static_cast<int>(std::floor(ext[k] / h)) + 1;
    auto cell_of = [&](const Point& p, int k) {
        int c = static_cast<int>(std::floor((p[k] - box.lo[k]) / h));
        return std::clamp(c, 0, dim[k] - 1);
    };
    const std::size_t ncells = std::size_t(dim[0]) * dim[1] * dim[2];
    std::vector<std::int64_t> start(ncells + 1, 0);
    std::int64_t entries = 0;
    for (Index t : tris) {
        int lo[3], hi[3];
        for (int k = 0; k < 3; ++k) {
            lo[k] = cell_of(tb[t].lo, k);
            hi[k] = cell_of(tb[t].hi, k);
        }
        const std::int64_t n = std::int64_t(hi[0] - lo[0] + 1) * (hi[1] - lo[1] + 1) * (hi[2] - lo[2] + 1);
        entries += n;
        if (entries > opt.max_intersection_work) return res;  // not computed
        for (int z = lo[2]; z <= hi[2]; ++z)
            for (int y = lo[1]; y <= hi[1]; ++y)
                for (int x = lo[0]; x <= hi[0]; ++x) ++start[(std::size_t(z) * dim[1] + y) * dim[0] + x + 1];
    }
    // candidate pair count bound: sum over cells of n^2 / 2
    std::int64_t pair_work = 0;
    for (std::size_t c = 0; c < ncells; ++c) pair_work += start[c + 1] * (start[c + 1] - 1) / 2;
    if (pair_work + entries > opt.max_intersection_work) return res;
    for (std::size_t c = 0; c < ncells; ++c) start[c + 1] += start[c];
    std::vector<Index> items(static_cast<std::size_t>(entries));
    {
        std::vector<std::int64_t> fill(start.begin(), start.end() - 1);
        for (Index t : tris) {
            int lo[3], hi[3];
            for (int k = 0; k < 3; ++k) {
                lo[k] = cell_of(tb[t].lo, k);
                hi[k] = cell_of(tb[t].hi, k);
            }
            for (int z = lo[2]; z <= hi[2]; ++z)
                for (int y = lo[1]; y <= hi[1]; ++y)
                    for (int x = lo[0]; x <= hi[0]; ++x) items[fill[(std::size_t(z) * dim[1] + y) * dim[0] + x]++] = t;
        }
    }
    const int nthreads = resolve_threads(opt.threads);
    const int blocks = std::max(1, std::min<int>(nthreads, static_cast<int>(ncells)));
    std::vector<std::vector<std::array<Index, 2>>> found(static_cast<std::size_t>(blocks));
    parallel_blocks(
        ncells, blocks,
        [&](std::size_t c0, std::size_t c1, int block) {
            auto& out = found[static_cast<std::size_t>(block)];
            for (std::size_t c = c0; c < c1; ++c) {
                const int cx = static_cast<int>(c % dim[0]), cy = static_cast<int>((c / dim[0]) % dim[1]),
                          cz = static_cast<int>(c / (std::size_t(dim[0]) * dim[1]));
                for (std::int64_t i = start[c]; i < start[c + 1]; ++i) {
                    const Index ti = items[i];
                    const Box& bi = tb[ti];
                    const Tri& a = m.triangles[ti];
                    for (std::int64_t j = i + 1; j < start[c + 1]; ++j) {
                        const Index tj = items[j];
                        const Box& bj = tb[tj];
                        if ((bi.hi.array() < bj.lo.array()).any() || (bj.hi.array() < bi.lo.array()).any()) continue;
                        // test each pair once: in the cell holding the low corner of the overlap box
                        const Point lo = bi.lo.cwiseMax(bj.lo);
                        if (cell_of(lo, 0) != cx || cell_of(lo, 1) != cy || cell_of(lo, 2) != cz) continue;
                        const Tri& b = m.triangles[tj];
                        bool share = false;
                        for (Index u : a)
                            for (Index v : b) share |= (u == v);
                        if (share) continue;
                        const Point* A[3] = {&m.points[a[0]], &m.points[a[1]], &m.points[a[2]]};
                        const Point* B[3] = {&m.points[b[0]], &m.points[b[1]], &m.points[b[2]]};
                        if (diag_triangles_cross(A, B)) out.push_back({std::min(ti, tj), std::max(ti, tj)});
                    }
                }
            }
        },
        1);
    std::vector<std::array<Index, 2>> all;
    for (auto& f : found) all.insert(all.end(), f.begin(), f.end());
    std::sort(all.begin(), all.end());
    res.computed = true;
    res.count = static_cast<Index>(all.size());
    if (all.size() > opt.max_reported_pairs) all.resize(opt.max_reported_pairs);
    res.pairs = std::move(all);
    return res;
}

}  // namespace detail

/// Computes the diagnostics of a triangle surface (see the header comment for the definitions).
inline SurfaceDiagnostics diagnose_surface(const SurfaceMesh& m, const SurfaceDiagnosticsOptions& opt = {}) {
    SurfaceDiagnostics d;
    const std::size_t np = m.points.size(), nt = m.triangles.size();
    d.num_points = static_cast<Index>(np);
    d.num_triangles = static_cast<Index>(nt);

    // --- indices, degenerate triangles, referenced points
    std::vector<char> skip(nt, 0), used(np, 0), finite(np, 1);
    for (std::size_t v = 0; v < np; ++v)
        if (!m.points[v].allFinite()) {
            finite[v] = 0;
            ++d.num_nonfinite_points;
        }
    for (std::size_t t = 0; t < nt; ++t) {
        const Tri& tr = m.triangles[t];
        bool bad = false;
        for (Index v : tr) bad |= (v < 0 || static_cast<std::size_t>(v) >= np);
        if (bad) {
            ++d.num_invalid_indices;
            skip[t] = 1;
            continue;
        }
        if (!finite[tr[0]] || !finite[tr[1]] || !finite[tr[2]]) {
            skip[t] = 1;
            continue;
        }
        for (Index v : tr) used[v] = 1;
        if (tr[0] == tr[1] || tr[1] == tr[2] || tr[0] == tr[2]) {
            ++d.num_degenerate_triangles;
            skip[t] = 1;
            continue;
        }
        const Point& a = m.points[tr[0]];
        const Vec3 n = (m.points[tr[1]] - a).cross(m.points[tr[2]] - a);
        if (n.x() == 0.0 && n.y() == 0.0 && n.z() == 0.0) ++d.num_degenerate_triangles;
    }
    for (std::size_t v = 0; v < np; ++v)
        if (used[v]) {
            ++d.num_referenced_points;
            if (finite[v]) d.bounding_box.extend(m.points[v]);
        }
    d.num_unreferenced_points = d.num_points - d.num_referenced_points;
    d.bbox_diagonal = d.bounding_box.diagonal();

    // --- duplicate positions (over all points)
    {
        std::vector<Index> order;
        order.reserve(np);
        for (std::size_t v = 0; v < np; ++v)
            if (finite[v]) order.push_back(static_cast<Index>(v));
        auto less = [&](Index a, Index b) {
            const Point &p = m.points[a], &q = m.points[b];
            if (p.x() != q.x()) return p.x() < q.x();
            if (p.y() != q.y()) return p.y() < q.y();
            return p.z() < q.z();
        };
        std::sort(order.begin(), order.end(), less);
        for (std::size_t i = 1; i < order.size(); ++i)
            if (!less(order[i - 1], order[i])) ++d.num_duplicate_points;
    }

    // --- duplicate triangles (same vertex set)
    {
        std::vector<std::array<Index, 3>> keys;
        keys.reserve(nt);
        for (std::size_t t = 0; t < nt; ++t) {
            if (skip[t]) continue;
            std::array<Index, 3> k = m.triangles[t];
            std::sort(k.begin(), k.end());
            keys.push_back(k);
        }
        std::sort(keys.begin(), keys.end());
        for (std::size_t i = 1; i < keys.size(); ++i)
            if (keys[i] == keys[i - 1]) ++d.num_duplicate_triangles;
    }

    // --- edges: (key, triangle, forward) sorted by key
    struct HalfEdge {
        std::uint64_t key;
        Index tri;
        bool forward;  // traversed from the smaller to the larger index
    };
    std::vector<HalfEdge> he;
    he.reserve(3 * nt);
    for (std::size_t t = 0; t < nt; ++t) {
        if (skip[t]) continue;
        const Tri& tr = m.triangles[t];
        for (int k = 0; k < 3; ++k) {
            const Index a = tr[k], b = tr[(k + 1) % 3];
            const Index lo = std::min(a, b), hi = std::max(a, b);
            he.push_back({(std::uint64_t(std::uint32_t(lo)) << 32) | std::uint32_t(hi), static_cast<Index>(t), a < b});
        }
    }
    std::sort(he.begin(), he.end(), [](const HalfEdge& x, const HalfEdge& y) {
        return x.key != y.key ? x.key < y.key : x.tri < y.tri;
    });

    // --- components: triangles connected through shared vertices
    detail::DiagUnionFind vuf(np);
    for (std::size_t t = 0; t < nt; ++t)
        if (!skip[t]) {
            vuf.unite(m.triangles[t][0], m.triangles[t][1]);
            vuf.unite(m.triangles[t][0], m.triangles[t][2]);
        }
    std::vector<Index> comp_of_root(np, invalid_index);
    std::vector<Index> tri_comp(nt, invalid_index);
    for (std::size_t t = 0; t < nt; ++t) {
        if (skip[t]) continue;
        const Index r = vuf.find(m.triangles[t][0]);
        if (comp_of_root[r] == invalid_index) {
            comp_of_root[r] = static_cast<Index>(d.components.size());
            d.components.emplace_back();
        }
        tri_comp[t] = comp_of_root[r];
        ++d.components[tri_comp[t]].num_triangles;
    }
    d.num_components = static_cast<Index>(d.components.size());
    for (std::size_t v = 0; v < np; ++v)
        if (used[v] && comp_of_root[vuf.find(static_cast<Index>(v))] != invalid_index)
            ++d.components[comp_of_root[vuf.find(static_cast<Index>(v))]].num_vertices;

    // --- edge classification
    detail::DiagUnionFind buf(np);  // boundary-edge graph
    std::vector<char> on_boundary(np, 0);
    for (std::size_t i = 0; i < he.size();) {
        std::size_t j = i + 1;
        while (j < he.size() && he[j].key == he[i].key) ++j;
        const std::size_t n = j - i;
        const Index a = static_cast<Index>(he[i].key >> 32), b = static_cast<Index>(he[i].key & 0xffffffffu);
        ComponentDiagnostics& c = d.components[tri_comp[he[i].tri]];
        ++d.num_edges;
        ++c.num_edges;
        if (n == 1) {
            ++d.num_boundary_edges;
            ++c.num_boundary_edges;
            buf.unite(a, b);
            on_boundary[a] = on_boundary[b] = 1;
        } else if (n == 2) {
            if (he[i].forward == he[i + 1].forward) ++d.num_inconsistent_edges;
        } else {
            ++d.num_nonmanifold_edges;
            ++c.num_nonmanifold_edges;
        }
        i = j;
    }
    {
        std::vector<char> seen(np, 0);
        for (std::size_t v = 0; v < np; ++v)
            if (on_boundary[v]) {
                const Index r = buf.find(static_cast<Index>(v));
                if (!seen[r]) {
                    seen[r] = 1;
                    ++d.num_boundary_loops;
                }
            }
    }

    // --- non-manifold vertices: incident triangles joined across edges at the vertex form > 1 fan
    {
        std::vector<Index> vstart(np + 1, 0);
        for (std::size_t t = 0; t < nt; ++t)
            if (!skip[t])
                for (Index v : m.triangles[t]) ++vstart[v + 1];
        for (std::size_t v = 0; v < np; ++v) vstart[v + 1] += vstart[v];
        std::vector<Index> vtris(static_cast<std::size_t>(vstart[np]));
        {
            std::vector<Index> fill(vstart.begin(), vstart.end() - 1);
            for (std::size_t t = 0; t < nt; ++t)
                if (!skip[t])
                    for (Index v : m.triangles[t]) vtris[fill[v]++] = static_cast<Index>(t);
        }
        std::vector<std::pair<Index, Index>> nb;  // (other vertex, local triangle slot)
        std::vector<Index> local;
        for (std::size_t v = 0; v < np; ++v) {
            const Index b0 = vstart[v], b1 = vstart[v + 1];
            if (b1 - b0 <= 1) continue;
            nb.clear();
            for (Index k = b0; k < b1; ++k) {
                const Tri& tr = m.triangles[vtris[k]];
                for (Index w : tr)
                    if (w != static_cast<Index>(v)) nb.emplace_back(w, k - b0);
            }
            std::sort(nb.begin(), nb.end());
            local.resize(static_cast<std::size_t>(b1 - b0));
            std::iota(local.begin(), local.end(), Index{0});
            auto find = [&](Index x) {
                while (local[x] != x) x = local[x] = local[local[x]];
                return x;
            };
            Index fans = b1 - b0;
            for (std::size_t i = 1; i < nb.size(); ++i)
                if (nb[i].first == nb[i - 1].first) {
                    const Index x = find(nb[i].second), y = find(nb[i - 1].second);
                    if (x != y) {
                        local[std::max(x, y)] = std::min(x, y);
                        --fans;
                    }
                }
            if (fans > 1) {
                ++d.num_nonmanifold_vertices;
                const Index c = comp_of_root[vuf.find(static_cast<Index>(v))];
                if (c != invalid_index) ++d.components[c].num_nonmanifold_vertices;
            }
        }
    }

    // --- per component: closed, manifold, Euler, genus, volume
    const Point centre = d.bounding_box.empty() ? Point::Zero() : d.bounding_box.center();
    for (std::size_t t = 0; t < nt; ++t) {
        if (skip[t]) continue;
        const Tri& tr = m.triangles[t];
        const Vec3 a = m.points[tr[0]] - centre, b = m.points[tr[1]] - centre, c = m.points[tr[2]] - centre;
        const double v6 = a.dot(b.cross(c));
        d.components[tri_comp[t]].signed_volume += v6 / 6.0;
    }
    d.genus = d.components.empty() ? -1 : 0;
    for (auto& c : d.components) {
        c.euler_characteristic = std::int64_t(c.num_vertices) - c.num_edges + c.num_triangles;
        c.closed = c.num_boundary_edges == 0 && c.num_nonmanifold_edges == 0;
        c.manifold = c.num_nonmanifold_edges == 0 && c.num_nonmanifold_vertices == 0;
        if (c.closed && c.manifold && (2 - c.euler_characteristic) % 2 == 0 && c.euler_characteristic <= 2)
            c.genus = static_cast<int>((2 - c.euler_characteristic) / 2);
        if (c.genus < 0) d.genus = -1;
        else if (d.genus >= 0) d.genus += c.genus;
        d.signed_volume += c.signed_volume;
    }
    d.euler_characteristic = 0;
    for (const auto& c : d.components) d.euler_characteristic += c.euler_characteristic;
    d.closed = !d.components.empty() && d.num_boundary_edges == 0 && d.num_nonmanifold_edges == 0;
    d.manifold = d.num_nonmanifold_edges == 0 && d.num_nonmanifold_vertices == 0;
    d.consistently_oriented = d.num_inconsistent_edges == 0;
    if (d.components.empty()) d.orientation = SurfaceOrientation::undetermined;
    else if (!d.consistently_oriented) d.orientation = SurfaceOrientation::inconsistent;
    else if (!d.closed) d.orientation = SurfaceOrientation::open;
    else if (d.signed_volume > 0) d.orientation = SurfaceOrientation::outward;
    else if (d.signed_volume < 0) d.orientation = SurfaceOrientation::inward;
    else d.orientation = SurfaceOrientation::undetermined;

    if (opt.self_intersections) {
        auto r = detail::diag_self_intersections(m, skip, opt);
        d.self_intersections_computed = r.computed;
        d.num_self_intersecting_pairs = r.count;
        d.self_intersecting_pairs = std::move(r.pairs);
    }
    return d;
}

namespace detail {
inline void json_num(std::string& o, double v) {
    if (!std::isfinite(v)) {
        o += "null";
        return;
    }
    char buf[32];
    auto r = std::to_chars(buf, buf + sizeof buf, v);
    o.append(buf, r.ptr);
}
inline void json_key(std::string& o, const char* k, bool& first) {
    if (!first) o += ',';
    first = false;
    o += '"';
    o += k;
    o += "\":";
}
}  // namespace detail

/// The diagnostics as one compact JSON object (keys as the field names; bounding_box as lo/hi arrays;
/// components as an array of objects; non-finite numbers as null).
inline std::string to_json(const SurfaceDiagnostics& d) {
    using detail::json_key;
    using detail::json_num;
    std::string o = "{";
    bool f = true;
    auto num = [&](const char* k, double v) { json_key(o, k, f), json_num(o, v); };
    auto integer = [&](const char* k, std::int64_t v) { json_key(o, k, f), o += std::to_string(v); };
    auto boolean = [&](const char* k, bool v) { json_key(o, k, f), o += v ? "true" : "false"; };
    integer("num_points", d.num_points);
    integer("num_triangles", d.num_triangles);
    integer("num_referenced_points", d.num_referenced_points);
    integer("num_unreferenced_points", d.num_unreferenced_points);
    integer("num_duplicate_points", d.num_duplicate_points);
    integer("num_degenerate_triangles", d.num_degenerate_triangles);
    integer("num_duplicate_triangles", d.num_duplicate_triangles);
    integer("num_invalid_indices", d.num_invalid_indices);
    integer("num_nonfinite_points", d.num_nonfinite_points);
    json_key(o, "bounding_box", f);
    if (d.bounding_box.empty()) {
        o += "null";
    } else {
        o += "{\"lo\":[";
        for (int k = 0; k < 3; ++k) (k ? o += "," : o), json_num(o, d.bounding_box.lo[k]);
        o += "],\"hi\":[";
        for (int k = 0; k < 3; ++k) (k ? o += "," : o), json_num(o, d.bounding_box.hi[k]);
        o += "]}";
    }
    num("bbox_diagonal", d.bbox_diagonal);
    integer("num_edges", d.num_edges);
    integer("num_boundary_edges", d.num_boundary_edges);
    integer("num_boundary_loops", d.num_boundary_loops);
    integer("num_nonmanifold_edges", d.num_nonmanifold_edges);
    integer("num_nonmanifold_vertices", d.num_nonmanifold_vertices);
    integer("num_inconsistent_edges", d.num_inconsistent_edges);
    boolean("closed", d.closed);
    boolean("manifold", d.manifold);
    boolean("consistently_oriented", d.consistently_oriented);
    integer("num_components", d.num_components);
    integer("euler_characteristic", d.euler_characteristic);
    integer("genus", d.genus);
    num("signed_volume", d.signed_volume);
    json_key(o, "orientation", f);
    o += '"';
    o += to_string(d.orientation);
    o += '"';
    boolean("self_intersections_computed", d.self_intersections_computed);
    integer("num_self_intersecting_pairs", d.num_self_intersecting_pairs);
    json_key(o, "self_intersecting_pairs", f);
    o += '[';
    for (std::size_t i = 0; i < d.self_intersecting_pairs.size(); ++i) {
        if (i) o += ',';
        o += '[' + std::to_string(d.self_intersecting_pairs[i][0]) + ',' + std::to_string(d.self_intersecting_pairs[i][1]) + ']';
    }
    o += ']';
    json_key(o, "components", f);
    o += '[';
    for (std::size_t i = 0; i < d.components.size(); ++i) {
        const auto& c = d.components[i];
        if (i) o += ',';
        bool cf = true;
        o += '{';
        auto ci = [&](const char* k, std::int64_t v) { json_key(o, k, cf), o += std::to_string(v); };
        ci("num_triangles", c.num_triangles);
        ci("num_vertices", c.num_vertices);
        ci("num_edges", c.num_edges);
        ci("num_boundary_edges", c.num_boundary_edges);
        ci("num_nonmanifold_edges", c.num_nonmanifold_edges);
        ci("num_nonmanifold_vertices", c.num_nonmanifold_vertices);
        ci("euler_characteristic", c.euler_characteristic);
        json_key(o, "closed", cf), o += c.closed ? "true" : "false";
        json_key(o, "manifold", cf), o += c.manifold ? "true" : "false";
        ci("genus", c.genus);
        json_key(o, "signed_volume", cf), json_num(o, c.signed_volume);
        o += '}';
    }
    o += "]}";
    return o;
}

/// A one-paragraph plain-text summary (for hexgen-inspect), e.g.
/// "5804 triangles, 2904 vertices (0 unreferenced, 1 duplicate positions); closed, manifold, 1 component,
///  genus 0; orientation outward (signed volume 0.047); bbox diagonal 1.217; 83 self-intersecting pairs."
inline std::string summary_text(const SurfaceDiagnostics& d) {
    auto g = [](double v) {
        char buf[32];
        auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 4);
        return std::string(buf, r.ptr);
    };
    std::string s = std::to_string(d.num_triangles) + " triangles, " + std::to_string(d.num_referenced_points) +
                    " vertices (" + std::to_string(d.num_unreferenced_points) + " unreferenced, " +
                    std::to_string(d.num_duplicate_points) + " duplicate positions)";
    if (d.num_degenerate_triangles) s += ", " + std::to_string(d.num_degenerate_triangles) + " degenerate triangles";
    if (d.num_duplicate_triangles) s += ", " + std::to_string(d.num_duplicate_triangles) + " duplicate triangles";
    if (d.num_invalid_indices) s += ", " + std::to_string(d.num_invalid_indices) + " triangles with invalid indices";
    if (d.num_nonfinite_points) s += ", " + std::to_string(d.num_nonfinite_points) + " non-finite points";
    s += "; ";
    if (d.closed) s += "closed";
    else s += "open (" + std::to_string(d.num_boundary_edges) + " boundary edges in " +
              std::to_string(d.num_boundary_loops) + " loops)";
    if (d.manifold) s += ", manifold";
    else s += ", non-manifold (" + std::to_string(d.num_nonmanifold_edges) + " edges, " +
              std::to_string(d.num_nonmanifold_vertices) + " vertices)";
    s += ", " + std::to_string(d.num_components) + (d.num_components == 1 ? " component" : " components");
    if (d.genus >= 0) s += ", genus " + std::to_string(d.genus);
    s += "; orientation " + std::string(to_string(d.orientation));
    if (d.orientation == SurfaceOrientation::inconsistent)
        s += " (" + std::to_string(d.num_inconsistent_edges) + " edges)";
    s += " (signed volume " + g(d.signed_volume) + "); bbox diagonal " + g(d.bbox_diagonal) + "; ";
    if (d.self_intersections_computed)
        s += std::to_string(d.num_self_intersecting_pairs) + " self-intersecting pairs.";
    else
        s += "self-intersections not computed.";
    return s;
}

HEXGEN_NAMESPACE_END
