// hexgen/tree/criteria_sharp.hpp
// Refinement at sharp corners and creases of the input surface (convex, and optionally concave).
//
// Why: the buffer-zone clearance keeps the core about one local cell away from the surface, so at a convex
// corner of small solid angle the core's own corner lies several cells from the surface's (about e / sin of
// the half opening angle for a clearance e), and the projection puts the core's corner vertex onto a face,
// not onto the corner: the corner is cut by a few local cells (tetrahedron: 3.6 finest cells). Creases with a
// small dihedral angle lose their edge the same way. Smaller cells near them shrink that distance with the cell.
//
//   sharp_points(surface, options)   sample points at the sharp convex features: every convex vertex whose
//                                    angle defect exceeds corner_defect (and concave one, with `concave`), and points every `spacing` along
//                                    every convex (or concave) edge whose normals differ by more than crease_angle degrees
//                                    (the surface must be closed and consistently oriented outward, as
//                                    SurfaceIndex::surface() is).
//   SharpHalo                        criterion: a cell at level >= from_level and below `level` is split when
//                                    a sample point lies within radius x (the child's edge) + half the cell
//                                    diagonal of its centre. The ball shrinks with the level, so the levels
//                                    grade outward from the feature: every finer level covers about `radius`
//                                    of its own cells around it, each coarser one twice as far.
#pragma once
#include <algorithm>
#include <cmath>
#include <map>
#include <utility>
#include <vector>

#include "../core/surface_mesh.hpp"
#include "../core/types.hpp"
#include "cell_view.hpp"
#include "point_halo.hpp"

HEXGEN_NAMESPACE_BEGIN

struct SharpPointOptions {
    /// A convex vertex is a corner when 2 pi minus the sum of its triangle angles exceeds this (radians).
    /// Default 1.2 (a cube corner has pi/2 = 1.57, a tetrahedron's sharp corners 3.67; scan noise stays far
    /// below 1).
    double corner_defect = 1.2;
    /// A convex edge is a crease when its two triangle normals differ by more than this (degrees). Default 80
    /// (a cube edge has 90; the tetrahedron's slanted edges 125).
    double crease_angle = 80.0;
    /// Distance between the sample points along a crease (world units, > 0). Default 1.
    double spacing = 1.0;
    /// Concave creases and corners too (a boundary that rounds a concave crease, or a boundary vertex the
    /// projection could not bring into it, stays about a local cell off the surface). Default on.
    bool concave = true;
    bool corners = true;  ///< sample the corners. Default on.
    bool creases = true;  ///< sample the creases. Default on.
};

/// Sample points at the sharp convex corners and creases (see the header comment). Vertices of edges with
/// other than two triangles and degenerate triangles are skipped (no crease, no corner through them).
inline std::vector<Point> sharp_points(const SurfaceMesh& s, const SharpPointOptions& o = {}) {
    std::vector<Point> out;
    const std::size_t nv = s.points.size();
    std::vector<Eigen::Vector3d> normal(s.triangles.size(), Eigen::Vector3d::Zero());
    std::vector<double> angle_sum(nv, 0.0);
    std::vector<char> bad(nv, 0);
    std::map<std::pair<int, int>, std::vector<int>> edges;  // (lo, hi) -> triangles
    for (std::size_t t = 0; t < s.triangles.size(); ++t) {
        const auto& tr = s.triangles[t];
        const Eigen::Vector3d n = (s.points[tr[1]] - s.points[tr[0]]).cross(s.points[tr[2]] - s.points[tr[0]]);
        const double len = n.norm();
        if (!(len > 0)) {
            for (int k = 0; k < 3; ++k) bad[tr[k]] = 1;
            continue;
        }
        normal[t] = n / len;
        for (int k = 0; k < 3; ++k) {
            const int a = tr[k], b = tr[(k + 1) % 3], c = tr[(k + 2) % 3];
            const Eigen::Vector3d u = s.points[b] - s.points[a], v = s.points[c] - s.points[a];
            angle_sum[a] += std::atan2(u.cross(v).norm(), u.dot(v));
            edges[{std::min(a, b), std::max(a, b)}].push_back(static_cast<int>(t));
        }
    }
    // vertex normal (angle-weighted is not needed: the convexity test below asks every neighbour)
    std::vector<Eigen::Vector3d> vn(nv, Eigen::Vector3d::Zero());
    std::vector<std::vector<int>> nbrs(nv);
    for (const auto& [e, ts] : edges) {
        if (ts.size() != 2) {
            bad[e.first] = bad[e.second] = 1;
            continue;
        }
        nbrs[e.first].push_back(e.second);
        nbrs[e.second].push_back(e.first);
    }
    for (std::size_t t = 0; t < s.triangles.size(); ++t)
        for (int k = 0; k < 3; ++k) vn[s.triangles[t][k]] += normal[t];
    if (o.corners)
        for (std::size_t v = 0; v < nv; ++v) {
            if (bad[v] || nbrs[v].size() < 3 || 2 * 3.14159265358979323846 - angle_sum[v] <= o.corner_defect) continue;
            const double len = vn[v].norm();
            if (!(len > 0)) continue;
            const Eigen::Vector3d n = vn[v] / len;
            bool convex = true, concave = true;  // every neighbour below / above the tangent plane of the mean normal
            for (int w : nbrs[v]) {
                const double h = n.dot(s.points[w] - s.points[v]);
                if (h >= 0) convex = false;
                if (h <= 0) concave = false;
            }
            if (convex || (o.concave && concave)) out.push_back(s.points[v]);
        }
    if (o.creases) {
        const double cos_limit = std::cos(o.crease_angle * 3.14159265358979323846 / 180.0);
        const double step = o.spacing > 0 ? o.spacing : 1.0;
        for (const auto& [e, ts] : edges) {
            if (ts.size() != 2 || bad[e.first] || bad[e.second]) continue;
            const Eigen::Vector3d& n0 = normal[ts[0]];
            const Eigen::Vector3d& n1 = normal[ts[1]];
            if (n0.isZero() || n1.isZero() || n0.dot(n1) >= cos_limit) continue;
            // convex: the far vertex of the second triangle lies below the first triangle's plane
            const auto& t1 = s.triangles[ts[1]];
            int far = t1[0];
            for (int k = 0; k < 3; ++k)
                if (t1[k] != e.first && t1[k] != e.second) far = t1[k];
            if (!o.concave && n0.dot(s.points[far] - s.points[e.first]) >= 0) continue;
            const Point& a = s.points[e.first];
            const Point& b = s.points[e.second];
            const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / step)));
            for (int i = 0; i <= n; ++i) out.push_back(a + (b - a) * (double(i) / n));
        }
    }
    return out;
}

/// Split cells at levels [from_level, level) near sample points (see the header comment). grid == nullptr
/// or empty: never splits.
struct SharpHalo {
    const PointGrid* grid = nullptr;
    int from_level = 0;    ///< cells coarser than this are left to the other criteria
    int level = 0;         ///< split cells below this level only
    double radius = 4.0;   ///< ball radius in edges of the child level. Default 4.
    bool operator()(const CellView& c) const {
        if (grid == nullptr || grid->empty() || c.level >= level || c.level < from_level) return false;
        return grid->any_within(c.center, radius * 0.5 * c.size + 0.5 * c.diagonal);
    }
};

HEXGEN_NAMESPACE_END
