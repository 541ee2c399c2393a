// hexgen/boundary/buffer_layer.hpp
// Projection and buffer layers (paper Sec. 2.3, Fig. 7 d): project the boundary vertices of the core
// mesh onto the surface and join each core boundary quad to its projected quad by one hex (or two, when
// layers = 2: the layer is split at the midpoints).
//
// Input:  core HexMesh whose boundary (mesh.boundary, outward, e.g. from clear_buffer_zone) is a closed
//         2-manifold; a surface object with closest_point(p).point (geometry/SurfaceIndex or a stand-in).
// Output: BufferLayerResult { HexMesh mesh; BufferLayerReport report; }. mesh holds the core hexes
//         (same ids, same points first) followed by the buffer hexes; its boundary is the projected quads,
//         outward; cell_attributes are carried over (a buffer hex takes the value of its core hex) and
//         "region" is set to 0 for core hexes, 1 for buffer hexes.
//
// Folding guard. Target of a boundary vertex v, by level (a vertex moves up a level while one of its
// buffer hexes fails the check):
//   level 0  the closest surface point t0 = closest_point(v)
//   level 1  closest_point(v + |t0 - v| n(v)), n(v) the area-averaged normal of the core quads at v:
//            a projection guided by the normal, which keeps neighbours in order on curved surfaces
//   level 2+ v + 2^-(level-1) (t1 - v): a point between the core vertex and the level-1 target
// Check of a buffer hex: scaled Jacobian > min_scaled_jacobian, no degenerate edge, and each corner of the
// projected quad turns the same way as the core quad normal. After max_level the hex is left as it is
// and counted in report.folded (the smoothing / untangling stage is the next line of defence).
//
// Usage:
//   BufferLayerResult r = add_buffer_layers(zone.core, index, {.layers = 2, .threads = 2});
#pragma once
#include <algorithm>
#include <cmath>
#include <vector>

#include "../core/hex_mesh.hpp"
#include "../core/parallel.hpp"
#include "../core/progress.hpp"
#include "../quality/scaled_jacobian.hpp"

HEXGEN_NAMESPACE_BEGIN

struct BufferLayerOptions {
    /// 1: one hex per boundary quad; 2: the layer is split in two at the midpoints. Default 1.
    int layers = 1;
    /// A buffer hex is accepted when its scaled Jacobian exceeds this. Default 0.02.
    double min_scaled_jacobian = 0.02;
    /// Last fallback level tried (see the header comment). Default 6.
    int max_level = 6;
    /// Threads for the projections (<= 0: all hardware threads). Default 1.
    int threads = 1;
    /// Progress callback (stage name "buffer_layer").
    Progress progress{};
};

struct BufferLayerReport {
    Index boundary_vertices = 0;
    Index normal_guided = 0;  ///< vertices that needed level >= 1
    Index blended = 0;        ///< vertices that needed level >= 2 (target off the surface)
    Index folded = 0;         ///< buffer hexes still failing the check after max_level
    Index buffer_hexes = 0;
    double min_buffer_scaled_jacobian = 1.0;  ///< over the buffer hexes of the unsplit layer
    double max_projection_distance = 0.0;     ///< longest core-vertex-to-target move
};

struct BufferLayerResult {
    HexMesh mesh;
    BufferLayerReport report;
};

/// Projects the core boundary onto the surface and adds the buffer layer(s) (see the header comment).
template <class Surface>
BufferLayerResult add_buffer_layers(const HexMesh& core, const Surface& surface, const BufferLayerOptions& opt = {}) {
    if (opt.layers != 1 && opt.layers != 2) throw Error("buffer layers: layers must be 1 or 2");
    HexMesh tmp;
    const HexMesh* cm = &core;
    if (core.boundary.empty() && !core.hexes.empty()) {
        tmp = core;
        compute_boundary(tmp);
        cm = &tmp;
    }
    const HexMesh& C = *cm;
    BufferLayerResult res;
    auto& rep = res.report;
    opt.progress.report("buffer_layer", 0.0);

    // boundary vertices
    const Index np = C.num_points();
    std::vector<Index> bid(np, invalid_index);
    std::vector<Index> bverts;
    for (const auto& q : C.boundary)
        for (Index v : q.nodes)
            if (bid[v] == invalid_index) {
                bid[v] = static_cast<Index>(bverts.size());
                bverts.push_back(v);
            }
    const std::size_t nb = bverts.size();
    rep.boundary_vertices = static_cast<Index>(nb);
    std::vector<Vec3> normal(nb, Vec3::Zero());
    std::vector<Vec3> qnormal(C.boundary.size());
    for (std::size_t i = 0; i < C.boundary.size(); ++i) {
        const auto& n = C.boundary[i].nodes;
        const Vec3 a = C.points[n[2]] - C.points[n[0]], b = C.points[n[3]] - C.points[n[1]];
        qnormal[i] = 0.5 * a.cross(b);
        for (Index v : n) normal[bid[v]] += qnormal[i];
    }
    for (auto& n : normal) {
        const double l = n.norm();
        if (l > 0) n /= l;
    }

    std::vector<Point> t0(nb), t1(nb, Point::Zero()), target(nb);
    std::vector<std::uint8_t> has_t1(nb, 0);
    std::vector<int> level(nb, 0);
    parallel_for(nb, opt.threads, [&](std::size_t i) { t0[i] = surface.closest_point(C.points[bverts[i]]).point; }, 256);
    target = t0;
    opt.progress.report("buffer_layer", 0.4);

    auto check = [&](std::size_t qi) {
        const auto& n = C.boundary[qi].nodes;
        std::array<Point, 8> P;
        for (int k = 0; k < 4; ++k) {
            P[k] = C.points[n[k]];
            P[k + 4] = target[bid[n[k]]];
        }
        const HexJacobian J = hex_jacobian(P);
        if (J.degenerate || !(J.scaled_jacobian > opt.min_scaled_jacobian)) return false;
        for (int k = 0; k < 4; ++k) {
            const Vec3 e1 = P[4 + (k + 1) % 4] - P[4 + k], e2 = P[4 + (k + 3) % 4] - P[4 + k];
            if (!(e1.cross(e2).dot(qnormal[qi]) > 0)) return false;
        }
        return true;
    };

    std::vector<std::uint8_t> ok(C.boundary.size(), 0);
    std::vector<std::uint8_t> bump(nb, 0);
    for (int round = 0;; ++round) {
        parallel_for(C.boundary.size(), opt.threads, [&](std::size_t qi) { ok[qi] = check(qi); });
        bool any = false;
        std::fill(bump.begin(), bump.end(), 0);
        for (std::size_t qi = 0; qi < C.boundary.size(); ++qi)
            if (!ok[qi])
                for (Index v : C.boundary[qi].nodes)
                    if (level[bid[v]] < opt.max_level) bump[bid[v]] = 1, any = true;
        if (!any) break;
        std::vector<std::size_t> moved;
        for (std::size_t i = 0; i < nb; ++i)
            if (bump[i]) moved.push_back(i);
        parallel_for(moved.size(), opt.threads, [&](std::size_t k) {
            const std::size_t i = moved[k];
            const int L = ++level[i];
            const Point& p = C.points[bverts[i]];
            if (!has_t1[i]) {
                t1[i] = surface.closest_point(p + (t0[i] - p).norm() * normal[i]).point;
                has_t1[i] = 1;
            }
            target[i] = L == 1 ? t1[i] : Point(p + std::ldexp(1.0, -(L - 1)) * (t1[i] - p));
        }, 64);
    }
    for (std::size_t i = 0; i < nb; ++i) {
        rep.normal_guided += level[i] >= 1;
        rep.blended += level[i] >= 2;
        rep.max_projection_distance = std::max(rep.max_projection_distance, (target[i] - C.points[bverts[i]]).norm());
    }
    opt.progress.report("buffer_layer", 0.8);

    // assemble
    HexMesh& M = res.mesh;
    M.points = C.points;
    M.hexes = C.hexes;
    const Index top0 = static_cast<Index>(M.points.size());
    M.points.insert(M.points.end(), target.begin(), target.end());
    Index mid0 = invalid_index;
    if (opt.layers == 2) {
        mid0 = static_cast<Index>(M.points.size());
        for (std::size_t i = 0; i < nb; ++i) M.points.push_back(0.5 * (C.points[bverts[i]] + target[i]));
    }
    for (const auto& [name, values] : C.cell_attributes) {
        if (values.size() != C.hexes.size()) continue;
        auto& out = M.cell_attributes[name];
        out = values;
        for (const auto& q : C.boundary) {
            const std::int32_t val = q.hex != invalid_index ? values[q.hex] : 0;
            for (int l = 0; l < opt.layers; ++l) out.push_back(val);
        }
    }
    for (std::size_t qi = 0; qi < C.boundary.size(); ++qi) {
        const auto& n = C.boundary[qi].nodes;
        std::array<Point, 8> P;
        Quad top{}, mid{};
        for (int k = 0; k < 4; ++k) {
            P[k] = C.points[n[k]];
            P[k + 4] = target[bid[n[k]]];
            top[k] = top0 + bid[n[k]];
            if (opt.layers == 2) mid[k] = mid0 + bid[n[k]];
        }
        const HexJacobian J = hex_jacobian(P);
        rep.min_buffer_scaled_jacobian = std::min(rep.min_buffer_scaled_jacobian, J.scaled_jacobian);
        rep.folded += !ok[qi];
        if (opt.layers == 1) {
            M.hexes.push_back({n[0], n[1], n[2], n[3], top[0], top[1], top[2], top[3]});
        } else {
            M.hexes.push_back({n[0], n[1], n[2], n[3], mid[0], mid[1], mid[2], mid[3]});
            M.hexes.push_back({mid[0], mid[1], mid[2], mid[3], top[0], top[1], top[2], top[3]});
        }
        M.boundary.push_back({top, M.num_hexes() - 1, 1, C.boundary[qi].tag});
    }
    auto& region = M.cell_attributes["region"];
    region.assign(M.hexes.size(), 1);
    std::fill(region.begin(), region.begin() + C.num_hexes(), 0);
    rep.buffer_hexes = M.num_hexes() - C.num_hexes();
    opt.progress.report("buffer_layer", 1.0);
    return res;
}

HEXGEN_NAMESPACE_END
