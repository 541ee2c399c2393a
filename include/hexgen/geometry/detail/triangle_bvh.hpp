// hexgen/geometry/detail/triangle_bvh.hpp
// Bounding-volume hierarchy over triangles in flat arrays (binned SAH build), the data structure behind
// SurfaceIndex's closest-point and winding-number queries.
//
// build(points, triangles, ids) builds over the triangles listed in ids:
//   nodes      32-byte nodes: float box (rounded outward, so it contains the double-precision triangles),
//              and either a leaf range [first, first+count) of the leaf-ordered triangles (count > 0) or
//              the index of the first of two adjacent children (count == 0). Node 0 is the root; children
//              always have larger indices than their parent.
//   order      leaf order -> triangle id
//   corners    leaf order -> the three corners (a, b, c) and the unit normal (b - a) x (c - a) / |.|, contiguous
//              (one 96-byte record per triangle: the closest-point inner loop reads one record)
//   wide       the same tree collapsed to 4-wide nodes (BvhNode4, 128 bytes: the four child boxes as float
//              structure-of-arrays, so the closest-point traversal tests four boxes at once), built from the
//              binary nodes by opening the child of largest surface area until four children are collected.
//              Its leaves are the top-most binary subtrees of at most wide_leaf_max triangles (a subtree's
//              triangles are contiguous in leaf order); a wide leaf refers to its triangles' packets.
//   packets    the wide leaves' triangles in float SoA packets of four (TriPacket4, triangle_packet.hpp), in
//              leaf order: a wide leaf of count triangles starting at leaf position f has ceil(count / 4)
//              consecutive packets, the first holding positions f .. f+3.
// Split: 12-bin SAH along the longest axis of the centroid box; a node of at most 4 triangles, or of at most
// 8 whose best split does not beat the leaf cost, is a leaf. Past depth 40, or when all centroids coincide,
// the split is the object median (so the depth stays below 40 + log2(n) and the query stacks are bounded).
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>
#if defined(__SSE2__) || defined(_M_X64)
#include <immintrin.h>
#define HEXGEN_BVH_SSE 1
#endif

#include "../../core/config.hpp"
#include "../../core/parallel.hpp"
#include "../../core/types.hpp"
#include "triangle_packet.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail {

struct BvhNode {
    float lo[3];
    float hi[3];
    std::int32_t index;  ///< leaf: first leaf-ordered triangle; internal: first child (second is index + 1)
    std::int32_t count;  ///< leaf: number of triangles (> 0); internal: 0
    bool leaf() const { return count > 0; }
    /// Squared distance from p to the box (0 inside).
    double distance2(const Point& p) const {
        double d2 = 0;
        for (int k = 0; k < 3; ++k) {
            const double a = static_cast<double>(lo[k]) - p[k];
            const double b = p[k] - static_cast<double>(hi[k]);
            const double d = a > 0 ? a : (b > 0 ? b : 0.0);
            d2 += d * d;
        }
        return d2;
    }
};
static_assert(sizeof(BvhNode) == 32, "BVH nodes are 32 bytes");

inline constexpr int bvh_max_stack = 128;  ///< depth bound is 40 + 31 + 1
/// A subtree of at most this many triangles is one leaf of the wide tree (its triangles in ceil(n / 4) packets):
/// 12 measured fastest for closest points on armadillo and igea (4: the binary leaves, -7%; 8 and 16: within 2%).
inline constexpr int wide_leaf_max = 12;

/// 4-wide node: child k has box (lo[.][k], hi[.][k]); count[k] > 0: a leaf of count[k] triangles, whose
/// ceil(count[k] / 4) packets start at packets[child[k]]; count[k] == 0: the wide node child[k]; count[k] < 0:
/// empty slot (its box is empty: lo = +inf, hi = -inf, so its distance is +inf).
struct alignas(64) BvhNode4 {
    float lo[3][4];
    float hi[3][4];
    std::int32_t child[4];
    std::int32_t count[4];
    /// Squared float distances from (px, py, pz) to the four child boxes (0 inside, +inf for empty slots);
    /// returns the bit mask of the children with d2 <= thr.
    int distance2(float px, float py, float pz, float thr, float* d2) const {
#ifdef HEXGEN_BVH_SSE
        const __m128 zero = _mm_setzero_ps();
        const __m128 x = _mm_set1_ps(px), y = _mm_set1_ps(py), z = _mm_set1_ps(pz);
        const __m128 dx = _mm_max_ps(_mm_max_ps(_mm_sub_ps(_mm_load_ps(lo[0]), x), _mm_sub_ps(x, _mm_load_ps(hi[0]))), zero);
        const __m128 dy = _mm_max_ps(_mm_max_ps(_mm_sub_ps(_mm_load_ps(lo[1]), y), _mm_sub_ps(y, _mm_load_ps(hi[1]))), zero);
        const __m128 dz = _mm_max_ps(_mm_max_ps(_mm_sub_ps(_mm_load_ps(lo[2]), z), _mm_sub_ps(z, _mm_load_ps(hi[2]))), zero);
        const __m128 d = _mm_add_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)), _mm_mul_ps(dz, dz));
        _mm_storeu_ps(d2, d);
        return _mm_movemask_ps(_mm_cmple_ps(d, _mm_set1_ps(thr)));
#else
        int mask = 0;
        for (int k = 0; k < 4; ++k) {
            const float dx = std::max(std::max(lo[0][k] - px, px - hi[0][k]), 0.0f);
            const float dy = std::max(std::max(lo[1][k] - py, py - hi[1][k]), 0.0f);
            const float dz = std::max(std::max(lo[2][k] - pz, pz - hi[2][k]), 0.0f);
            d2[k] = dx * dx + dy * dy + dz * dz;
            if (d2[k] <= thr) mask |= 1 << k;
        }
        return mask;
#endif
    }
};
static_assert(sizeof(BvhNode4) == 128, "wide BVH nodes are 128 bytes");

/// A triangle in leaf order: corners c[0], c[1], c[2] and its unit normal (zero if degenerate).
struct LeafTriangle {
    Point v[3];
    Vec3 normal;
    const Point& operator[](int k) const { return v[k]; }
};

/// Build-time triangle reference: float box (rounded outward), float centroid, index into the id list.
struct PrimRef {
    float lo[3], hi[3], c[3];
    std::int32_t id;
};

/// Build-time float box.
struct FBox {
    float lo[3] = {std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity(),
                   std::numeric_limits<float>::infinity()};
    float hi[3] = {-std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity(),
                   -std::numeric_limits<float>::infinity()};
    void grow(const float* l, const float* h) {
        for (int k = 0; k < 3; ++k) {
            lo[k] = std::min(lo[k], l[k]);
            hi[k] = std::max(hi[k], h[k]);
        }
    }
    void grow(const FBox& b) { grow(b.lo, b.hi); }
    double half_area() const {
        double d[3];
        for (int k = 0; k < 3; ++k) d[k] = hi[k] > lo[k] ? static_cast<double>(hi[k]) - lo[k] : 0.0;
        return d[0] * d[1] + d[1] * d[2] + d[2] * d[0];
    }
};

struct TriangleBvh {
    struct Job {
        std::int32_t node, begin, end, depth;
        FBox box, cbox;  ///< bounds of the triangles and of their centroids
    };

    std::vector<BvhNode> nodes;
    std::vector<BvhNode4> wide;
    std::vector<Index> order;
    std::vector<LeafTriangle> corners;
    std::vector<TriPacket4> packets;

    void build(const std::vector<Point>& pts, const std::vector<Tri>& tris, std::span<const Index> ids, int threads = 1) {
        const std::size_t m = ids.size();
        nodes.clear();
        order.assign(ids.begin(), ids.end());
        corners.clear();
        packets.clear();
        wide.clear();
        if (m == 0) return;
        // triangle references, moved by the partitions (sequential access): float boxes rounded outward
        std::vector<PrimRef> prim(m);
        parallel_for(m, threads, [&](std::size_t i) {
            const Tri& t = tris[ids[i]];
            const Point &a = pts[t[0]], &b = pts[t[1]], &c = pts[t[2]];
            PrimRef& r = prim[i];
            for (int k = 0; k < 3; ++k) {
                r.lo[k] = round_down(std::min({a[k], b[k], c[k]}));
                r.hi[k] = round_up(std::max({a[k], b[k], c[k]}));
                r.c[k] = static_cast<float>((a[k] + b[k] + c[k]) / 3.0);
            }
            r.id = static_cast<std::int32_t>(i);
        });
        FBox root_box, root_cbox;
        for (const PrimRef& r : prim) {
            root_box.grow(r.lo, r.hi);
            root_cbox.grow(r.c, r.c);
        }
        constexpr int B = 12;
        // Splits jobs into out until the stack is empty; jobs reaching defer_depth go to deferred instead.
        auto run = [&](std::vector<BvhNode>& out, std::vector<Job> jobs, int defer_depth, std::vector<Job>* deferred) {
            while (!jobs.empty()) {
                const Job job = jobs.back();
                jobs.pop_back();
                if (deferred && job.depth == defer_depth) {
                    deferred->push_back(job);
                    continue;
                }
                BvhNode& nd = out[job.node];
                for (int k = 0; k < 3; ++k) {
                    nd.lo[k] = job.box.lo[k];
                    nd.hi[k] = job.box.hi[k];
                }
                const std::int32_t n = job.end - job.begin;
                nd.index = job.begin;
                nd.count = n;  // a leaf unless split below
                if (n <= 4) continue;
                int ax = 0;
                float ext[3];
                for (int k = 0; k < 3; ++k) ext[k] = job.cbox.hi[k] - job.cbox.lo[k];
                if (ext[1] > ext[ax]) ax = 1;
                if (ext[2] > ext[ax]) ax = 2;
                std::int32_t mid = -1;
                FBox lbox, rbox, lcbox, rcbox;
                if (job.depth < 40 && ext[ax] > 0) {
                    // binned SAH along the longest axis of the centroid box (both end bins are non-empty)
                    const float c0 = job.cbox.lo[ax];
                    const float scale = static_cast<float>(B) / ext[ax];
                    auto bin_of = [&](const PrimRef& r) { return std::min(B - 1, static_cast<int>((r.c[ax] - c0) * scale)); };
                    std::array<int, B> cnt{};
                    std::array<FBox, B> bb, cb;
                    for (std::int32_t i = job.begin; i < job.end; ++i) {
                        const PrimRef& r = prim[i];
                        const int q = bin_of(r);
                        ++cnt[q];
                        bb[q].grow(r.lo, r.hi);
                        cb[q].grow(r.c, r.c);
                    }
                    std::array<double, B> right_area{};
                    std::array<int, B> right_cnt{};
                    FBox acc;
                    int rc = 0;
                    for (int q = B - 1; q > 0; --q) {
                        acc.grow(bb[q]);
                        rc += cnt[q];
                        right_area[q] = acc.half_area();
                        right_cnt[q] = rc;
                    }
                    double best_cost = std::numeric_limits<double>::infinity();
                    int best_split = -1;
                    acc = FBox{};
                    int lc = 0;
                    for (int q = 0; q < B - 1; ++q) {
                        acc.grow(bb[q]);
                        lc += cnt[q];
                        if (lc == 0 || right_cnt[q + 1] == 0) continue;
                        const double cost = acc.half_area() * lc + right_area[q + 1] * right_cnt[q + 1];
                        if (cost < best_cost) {
                            best_cost = cost;
                            best_split = q;
                        }
                    }
                    if (best_split >= 0) {
                        const double area = job.box.half_area();
                        if (n <= 8 && best_cost + area >= area * n) continue;  // leaf: splitting does not pay
                        auto it = std::partition(prim.begin() + job.begin, prim.begin() + job.end,
                                                 [&](const PrimRef& r) { return bin_of(r) <= best_split; });
                        mid = static_cast<std::int32_t>(it - prim.begin());
                        for (int q = 0; q < B; ++q) {
                            (q <= best_split ? lbox : rbox).grow(bb[q]);
                            (q <= best_split ? lcbox : rcbox).grow(cb[q]);
                        }
                        if (mid <= job.begin || mid >= job.end) mid = -1;
                    }
                }
                if (mid < 0) {  // object median along the longest centroid axis (by id when all coincide)
                    mid = job.begin + n / 2;
                    std::nth_element(prim.begin() + job.begin, prim.begin() + mid, prim.begin() + job.end,
                                     [&](const PrimRef& a, const PrimRef& b) {
                                         return a.c[ax] < b.c[ax] || (a.c[ax] == b.c[ax] && a.id < b.id);
                                     });
                    lbox = rbox = lcbox = rcbox = FBox{};
                    for (std::int32_t i = job.begin; i < job.end; ++i) {
                        (i < mid ? lbox : rbox).grow(prim[i].lo, prim[i].hi);
                        (i < mid ? lcbox : rcbox).grow(prim[i].c, prim[i].c);
                    }
                }
                const std::int32_t child = static_cast<std::int32_t>(out.size());
                out[job.node].index = child;
                out[job.node].count = 0;
                out.push_back(BvhNode{});
                out.push_back(BvhNode{});
                jobs.push_back({child + 1, mid, job.end, job.depth + 1, rbox, rcbox});
                jobs.push_back({child, job.begin, mid, job.depth + 1, lbox, lcbox});
            }
        };
        nodes.reserve(2 * m / 3 + 2);
        nodes.push_back(BvhNode{});
        const int t = std::max(1, std::min(resolve_threads(threads), 64));
        int defer = 0;
        while ((1 << defer) < t) ++defer;
        const Job root{0, 0, static_cast<std::int32_t>(m), 0, root_box, root_cbox};
        if (t <= 1 || m < 4096) {
            run(nodes, {root}, -1, nullptr);
        } else {
            // top levels on this thread, the subtrees below depth `defer` in parallel, then appended
            std::vector<Job> deferred;
            run(nodes, {root}, defer, &deferred);
            std::vector<std::vector<BvhNode>> local(deferred.size());
            parallel_for(deferred.size(), t, [&](std::size_t k) {
                Job j = deferred[k];
                j.node = 0;
                local[k].reserve(2 * static_cast<std::size_t>(j.end - j.begin) / 3 + 2);
                local[k].push_back(BvhNode{});
                run(local[k], {j}, -1, nullptr);
            }, 1);
            for (std::size_t k = 0; k < deferred.size(); ++k) {
                const std::int32_t base = static_cast<std::int32_t>(nodes.size()) - 1;  // local c >= 1 -> base + c
                auto remap = [&](BvhNode nd) {
                    if (!nd.leaf()) nd.index += base;
                    return nd;
                };
                nodes[deferred[k].node] = remap(local[k][0]);
                for (std::size_t c = 1; c < local[k].size(); ++c) nodes.push_back(remap(local[k][c]));
            }
        }
        corners.resize(m);
        parallel_for(m, threads, [&](std::size_t i) {
            order[i] = ids[prim[i].id];
            const Tri& tr = tris[order[i]];
            LeafTriangle& lt = corners[i];
            lt.v[0] = pts[tr[0]];
            lt.v[1] = pts[tr[1]];
            lt.v[2] = pts[tr[2]];
            const Vec3 n = (lt.v[1] - lt.v[0]).cross(lt.v[2] - lt.v[0]);
            lt.normal = n.norm() > 0 ? Vec3(n.normalized()) : Vec3::Zero();
        });
        std::vector<std::int32_t> size;
        const std::vector<std::int32_t> first_packet = build_packets(threads, size);
        collapse_wide(first_packet, size);
    }

    /// Fills `packets` in leaf order, one run of packets per wide leaf: the top-most binary nodes holding at
    /// most wide_leaf_max triangles (a subtree's triangles are contiguous in leaf order). Returns, per binary
    /// node, the first packet of its wide leaf (-1: not a wide leaf), and the subtree sizes in `size`.
    std::vector<std::int32_t> build_packets(int threads, std::vector<std::int32_t>& size) {
        const std::size_t nn = nodes.size();
        std::vector<std::int32_t> first(nn);
        size.assign(nn, 0);
        for (std::size_t i = nn; i-- > 0;) {  // children have larger indices than their parent
            const BvhNode& nd = nodes[i];
            if (nd.leaf()) {
                first[i] = nd.index;
                size[i] = nd.count;
            } else {
                first[i] = std::min(first[nd.index], first[nd.index + 1]);
                size[i] = size[nd.index] + size[nd.index + 1];
            }
        }
        std::vector<std::int32_t> leaves;  // wide leaves by their first leaf position
        std::vector<std::int32_t> todo{0};
        while (!todo.empty()) {
            const std::int32_t i = todo.back();
            todo.pop_back();
            if (size[i] <= wide_leaf_max || nodes[i].leaf()) {
                leaves.push_back(i);
            } else {
                todo.push_back(nodes[i].index);
                todo.push_back(nodes[i].index + 1);
            }
        }
        std::sort(leaves.begin(), leaves.end(), [&](std::int32_t x, std::int32_t y) { return first[x] < first[y]; });
        std::vector<std::int32_t> first_packet(nn, -1);
        std::int32_t np = 0;
        for (const std::int32_t l : leaves) {
            first_packet[l] = np;
            np += (size[l] + 3) / 4;
        }
        packets.assign(static_cast<std::size_t>(np), TriPacket4{});
        parallel_for(leaves.size(), threads, [&](std::size_t i) {
            const std::int32_t l = leaves[i];
            for (std::int32_t q = 0; q * 4 < size[l]; ++q) {
                TriPacket4& pk = packets[first_packet[l] + q];
                pk.first = first[l] + 4 * q;
                pk.lanes = std::min(4, size[l] - 4 * q);
                for (int k = 0; k < pk.lanes; ++k) {
                    const LeafTriangle& t = corners[pk.first + k];
                    pk.set(k, t[0], t[1], t[2]);
                }
                pk.fill_from_lane0(pk.lanes);
            }
        }, 1024);
        return first_packet;
    }

    /// Builds `wide` from `nodes` (depth first, so a subtree's wide nodes are contiguous); a binary node with
    /// first_packet >= 0 is a wide leaf of size triangles.
    void collapse_wide(const std::vector<std::int32_t>& first_packet, const std::vector<std::int32_t>& size) {
        wide.clear();
        if (nodes.empty()) return;
        wide.reserve(nodes.size() / 3 + 1);
        struct Job {
            std::int32_t binary, slot;
        };
        std::vector<Job> jobs;
        jobs.push_back({0, 0});
        wide.emplace_back();
        while (!jobs.empty()) {
            const Job job = jobs.back();
            jobs.pop_back();
            std::int32_t list[4];
            int n = 0;
            const BvhNode& b = nodes[job.binary];
            if (first_packet[job.binary] >= 0) {
                list[n++] = job.binary;
            } else {
                list[n++] = b.index;
                list[n++] = b.index + 1;
            }
            while (n < 4) {  // open the entry of largest surface area that is not a wide leaf
                int pick = -1;
                double area = -1;
                for (int k = 0; k < n; ++k) {
                    const BvhNode& c = nodes[list[k]];
                    if (first_packet[list[k]] >= 0) continue;
                    double d[3];
                    for (int a = 0; a < 3; ++a) d[a] = static_cast<double>(c.hi[a]) - c.lo[a];
                    const double h = d[0] * d[1] + d[1] * d[2] + d[2] * d[0];
                    if (h > area) {
                        area = h;
                        pick = k;
                    }
                }
                if (pick < 0) break;
                const std::int32_t first = nodes[list[pick]].index;
                list[pick] = first;
                list[n++] = first + 1;
            }
            BvhNode4 w;
            for (int k = 0; k < 4; ++k) {
                if (k >= n) {
                    for (int a = 0; a < 3; ++a) {
                        w.lo[a][k] = std::numeric_limits<float>::infinity();
                        w.hi[a][k] = -std::numeric_limits<float>::infinity();
                    }
                    w.child[k] = 0;
                    w.count[k] = -1;
                    continue;
                }
                const BvhNode& c = nodes[list[k]];
                for (int a = 0; a < 3; ++a) {
                    w.lo[a][k] = c.lo[a];
                    w.hi[a][k] = c.hi[a];
                }
                if (first_packet[list[k]] >= 0) {
                    w.child[k] = first_packet[list[k]];
                    w.count[k] = size[list[k]];
                } else {
                    w.child[k] = static_cast<std::int32_t>(wide.size());
                    w.count[k] = 0;
                    wide.emplace_back();
                }
            }
            for (int k = n; k-- > 0;)
                if (w.count[k] == 0) jobs.push_back({list[k], w.child[k]});
            wide[job.slot] = w;
        }
    }

private:
    static float round_down(double x) {
        float f = static_cast<float>(x);
        if (static_cast<double>(f) > x) f = std::nextafter(f, -std::numeric_limits<float>::infinity());
        return f;
    }
    static float round_up(double x) {
        float f = static_cast<float>(x);
        if (static_cast<double>(f) < x) f = std::nextafter(f, std::numeric_limits<float>::infinity());
        return f;
    }
};

}  // namespace detail
HEXGEN_NAMESPACE_END
