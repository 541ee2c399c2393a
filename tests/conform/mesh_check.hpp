// Test helper: an exact conformity / validity check of a hex mesh that fills an axis-aligned box
// (used until conform/validate.hpp lands, and as an independent second opinion afterwards).
//   - every hex positive at all 8 corners and the centre (scaled Jacobian > 0)
//   - every face (4 vertex ids as a set) used by one or two hexes; the once-used faces form a closed
//     2-manifold (every boundary edge in exactly two boundary quads) and all lie on the box surface,
//     so there is no hanging node and no gap anywhere inside
//   - every point used, no two points at the same position
//   - the hex volumes (exact 2x2x2 Gauss integration of the trilinear Jacobian) add up to the box volume
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <string>
#include <unordered_map>
#include <vector>

#include <hexgen/core/hex_mesh.hpp>
#include <hexgen/quality/scaled_jacobian.hpp>

namespace hexgen_test {

struct MeshCheck {
    bool ok = false;
    std::string problem;
    double min_sj = 1.0, mean_sj = 0.0, volume = 0.0;
    long inverted = 0, nonmanifold_faces = 0, interior_boundary_quads = 0, open_edges = 0;
};

inline double hex_volume(const std::array<hexgen::Point, 8>& P) {
    const double g = 0.5 / std::sqrt(3.0);
    double vol = 0;
    for (int i = 0; i < 8; ++i) {
        const double r = 0.5 + ((i & 1) ? g : -g), s = 0.5 + ((i & 2) ? g : -g), t = 0.5 + ((i & 4) ? g : -g);
        const double N[8][3] = {
            {-(1 - s) * (1 - t), -(1 - r) * (1 - t), -(1 - r) * (1 - s)}, {(1 - s) * (1 - t), -r * (1 - t), -r * (1 - s)},
            {s * (1 - t), r * (1 - t), -r * s},                           {-s * (1 - t), (1 - r) * (1 - t), -(1 - r) * s},
            {-(1 - s) * t, -(1 - r) * t, (1 - r) * (1 - s)},              {(1 - s) * t, -r * t, r * (1 - s)},
            {s * t, r * t, r * s},                                        {-s * t, (1 - r) * t, (1 - r) * s}};
        Eigen::Matrix3d J = Eigen::Matrix3d::Zero();
        for (int a = 0; a < 8; ++a)
            for (int d = 0; d < 3; ++d) J.col(d) += N[a][d] * P[a];
        vol += J.determinant() / 8.0;
    }
    return vol;
}

inline MeshCheck check_box_mesh(const hexgen::HexMesh& m, const hexgen::Point& lo, const hexgen::Point& hi) {
    using hexgen::Index;
    MeshCheck r;
    double sum = 0;
    for (Index h = 0; h < m.num_hexes(); ++h) {
        const double q = hexgen::scaled_jacobian(m.corners(h));
        r.min_sj = std::min(r.min_sj, q);
        sum += q;
        if (!(q > 0)) ++r.inverted;
        r.volume += hex_volume(m.corners(h));
    }
    r.mean_sj = m.hexes.empty() ? 0 : sum / m.num_hexes();
    std::map<std::array<Index, 4>, std::pair<int, std::array<Index, 4>>> faces;
    for (Index h = 0; h < m.num_hexes(); ++h)
        for (int f = 0; f < 6; ++f) {
            const hexgen::Quad q = m.face(h, f);
            std::array<Index, 4> k = q;
            std::sort(k.begin(), k.end());
            auto& e = faces[k];
            ++e.first;
            e.second = q;
        }
    std::map<std::pair<Index, Index>, int> edges;
    const double tol = 1e-9 * (hi - lo).norm();
    for (const auto& [k, e] : faces) {
        if (e.first > 2) ++r.nonmanifold_faces;
        if (e.first != 1) continue;
        bool on_box = false;
        for (int a = 0; a < 3 && !on_box; ++a)
            for (double plane : {lo[a], hi[a]}) {
                bool all = true;
                for (Index v : e.second) all = all && std::abs(m.points[v][a] - plane) <= tol;
                on_box = on_box || all;
            }
        if (!on_box) ++r.interior_boundary_quads;
        for (int j = 0; j < 4; ++j) {
            Index a = e.second[j], b = e.second[(j + 1) % 4];
            ++edges[{std::min(a, b), std::max(a, b)}];
        }
    }
    for (const auto& [k, c] : edges)
        if (c != 2) ++r.open_edges;
    std::vector<char> used(m.points.size(), 0);
    for (const auto& h : m.hexes)
        for (Index v : h) used[v] = 1;
    const long unused = static_cast<long>(std::count(used.begin(), used.end(), 0));
    std::vector<std::array<double, 3>> pts;
    for (const auto& p : m.points) pts.push_back({p[0], p[1], p[2]});
    std::sort(pts.begin(), pts.end());
    long dup = 0;
    for (std::size_t i = 1; i < pts.size(); ++i) {
        double d = 0;
        for (int a = 0; a < 3; ++a) d = std::max(d, std::abs(pts[i][a] - pts[i - 1][a]));
        if (d <= tol) ++dup;
    }
    const double box = (hi - lo).prod();
    const double rel = std::abs(r.volume - box) / box;
    if (r.inverted) r.problem += "inverted hexes " + std::to_string(r.inverted) + "; ";
    if (r.nonmanifold_faces) r.problem += "faces in >2 hexes " + std::to_string(r.nonmanifold_faces) + "; ";
    if (r.interior_boundary_quads) r.problem += "unmatched interior faces " + std::to_string(r.interior_boundary_quads) + "; ";
    if (r.open_edges) r.problem += "non-manifold boundary edges " + std::to_string(r.open_edges) + "; ";
    if (unused) r.problem += "unused points " + std::to_string(unused) + "; ";
    if (dup) r.problem += "coincident points " + std::to_string(dup) + "; ";
    if (rel > 1e-12) r.problem += "volume off by " + std::to_string(rel) + "; ";
    r.ok = r.problem.empty();
    return r;
}

}  // namespace hexgen_test
