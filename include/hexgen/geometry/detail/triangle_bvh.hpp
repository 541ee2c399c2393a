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
//   corners    leaf order -> the three corners (a, b, c), contiguous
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

#include "../../core/config.hpp"
#include "../../core/parallel.hpp"
#include "../../core/types.hpp"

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

struct TriangleBvh {
    std::vector<BvhNode> nodes;
    std::vector<Index> order;
    std::vector<std::array<Point, 3>> corners;

    void build(const std::vector<Point>& pts, const std::vector<Tri>& tris, std::span<const Index> ids, int threads = 1) {
        const std::size_t m = ids.size();
        nodes.clear();
        order.assign(ids.begin(), ids.end());
        corners.clear();
        if (m == 0) return;
        std::vector<Point> cen(m), blo(m), bhi(m);
        parallel_for(m, threads, [&](std::size_t i) {
            const Tri& t = tris[ids[i]];
            const Point &a = pts[t[0]], &b = pts[t[1]], &c = pts[t[2]];
            blo[i] = a.cwiseMin(b).cwiseMin(c);
            bhi[i] = a.cwiseMax(b).cwiseMax(c);
            cen[i] = (a + b + c) / 3.0;
        });
        std::vector<std::int32_t> idx(m);
        for (std::size_t i = 0; i < m; ++i) idx[i] = static_cast<std::int32_t>(i);
        struct Job {
            std::int32_t node, begin, end, depth;
        };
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
                Point lo = Point::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
                Point clo = lo, chi = hi;
                for (std::int32_t i = job.begin; i < job.end; ++i) {
                    lo = lo.cwiseMin(blo[idx[i]]);
                    hi = hi.cwiseMax(bhi[idx[i]]);
                    clo = clo.cwiseMin(cen[idx[i]]);
                    chi = chi.cwiseMax(cen[idx[i]]);
                }
                BvhNode& nd = out[job.node];
                for (int k = 0; k < 3; ++k) {
                    nd.lo[k] = round_down(lo[k]);
                    nd.hi[k] = round_up(hi[k]);
                }
                const std::int32_t n = job.end - job.begin;
                auto make_leaf = [&] {
                    out[job.node].index = job.begin;
                    out[job.node].count = n;
                };
                if (n <= 4) {
                    make_leaf();
                    continue;
                }
                std::int32_t mid = -1;
                const Vec3 ext = chi - clo;
                if (job.depth < 40 && ext.maxCoeff() > 0) {
                    // binned SAH along the longest axis of the centroid box (both end bins are non-empty)
                    double best_cost = std::numeric_limits<double>::infinity();
                    int best_axis = -1, best_split = -1;
                    int ax = 0;
                    ext.maxCoeff(&ax);
                    {
                        std::array<int, B> cnt{};
                        std::array<Point, B> bl, bh;
                        for (int q = 0; q < B; ++q) {
                            bl[q] = Point::Constant(std::numeric_limits<double>::infinity());
                            bh[q] = -bl[q];
                        }
                        const double scale = B / ext[ax];
                        for (std::int32_t i = job.begin; i < job.end; ++i) {
                            const std::int32_t t = idx[i];
                            const int q = std::min(B - 1, static_cast<int>((cen[t][ax] - clo[ax]) * scale));
                            ++cnt[q];
                            bl[q] = bl[q].cwiseMin(blo[t]);
                            bh[q] = bh[q].cwiseMax(bhi[t]);
                        }
                        std::array<double, B> right_area{};
                        std::array<int, B> right_cnt{};
                        Point rl = Point::Constant(std::numeric_limits<double>::infinity()), rh = -rl;
                        int rc = 0;
                        for (int q = B - 1; q > 0; --q) {
                            if (cnt[q]) {
                                rl = rl.cwiseMin(bl[q]);
                                rh = rh.cwiseMax(bh[q]);
                            }
                            rc += cnt[q];
                            right_area[q] = half_area(rl, rh);
                            right_cnt[q] = rc;
                        }
                        Point ll = Point::Constant(std::numeric_limits<double>::infinity()), lh = -ll;
                        int lc = 0;
                        for (int q = 0; q < B - 1; ++q) {
                            if (cnt[q]) {
                                ll = ll.cwiseMin(bl[q]);
                                lh = lh.cwiseMax(bh[q]);
                            }
                            lc += cnt[q];
                            if (lc == 0 || right_cnt[q + 1] == 0) continue;
                            const double cost = half_area(ll, lh) * lc + right_area[q + 1] * right_cnt[q + 1];
                            if (cost < best_cost) {
                                best_cost = cost;
                                best_axis = ax;
                                best_split = q;
                            }
                        }
                    }
                    if (best_axis >= 0) {
                        const double leaf_cost = half_area(lo, hi) * n;
                        if (n <= 8 && best_cost + half_area(lo, hi) >= leaf_cost) {
                            make_leaf();
                            continue;
                        }
                        const double scale = B / ext[ax];
                        const double c0 = clo[ax];
                        auto it = std::partition(idx.begin() + job.begin, idx.begin() + job.end, [&](std::int32_t t) {
                            return std::min(B - 1, static_cast<int>((cen[t][ax] - c0) * scale)) <= best_split;
                        });
                        mid = static_cast<std::int32_t>(it - idx.begin());
                        if (mid <= job.begin || mid >= job.end) mid = -1;
                    }
                }
                if (mid < 0) {  // object median along the longest centroid axis (or by index if all coincide)
                    int ax = 0;
                    ext.maxCoeff(&ax);
                    mid = job.begin + n / 2;
                    if (ext[ax] > 0)
                        std::nth_element(idx.begin() + job.begin, idx.begin() + mid, idx.begin() + job.end,
                                         [&](std::int32_t a, std::int32_t b) {
                                             return cen[a][ax] < cen[b][ax] || (cen[a][ax] == cen[b][ax] && a < b);
                                         });
                }
                const std::int32_t child = static_cast<std::int32_t>(out.size());
                out.push_back(BvhNode{});
                out.push_back(BvhNode{});
                out[job.node].index = child;
                out[job.node].count = 0;
                jobs.push_back({child + 1, mid, job.end, job.depth + 1});
                jobs.push_back({child, job.begin, mid, job.depth + 1});
            }
        };
        nodes.reserve(2 * m / 3 + 2);
        nodes.push_back(BvhNode{});
        const int t = std::max(1, std::min(resolve_threads(threads), 64));
        int defer = 0;
        while ((1 << defer) < t) ++defer;
        if (t <= 1 || m < 4096) {
            run(nodes, {{0, 0, static_cast<std::int32_t>(m), 0}}, -1, nullptr);
        } else {
            // top levels on this thread, the subtrees below depth `defer` in parallel, then appended
            std::vector<Job> deferred;
            run(nodes, {{0, 0, static_cast<std::int32_t>(m), 0}}, defer, &deferred);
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
        for (std::size_t i = 0; i < m; ++i) {
            order[i] = ids[idx[i]];
            const Tri& t = tris[order[i]];
            corners[i] = {pts[t[0]], pts[t[1]], pts[t[2]]};
        }
    }

private:
    static double half_area(const Point& lo, const Point& hi) {
        const Vec3 d = (hi - lo).cwiseMax(Vec3::Zero());
        return d[0] * d[1] + d[1] * d[2] + d[2] * d[0];
    }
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
