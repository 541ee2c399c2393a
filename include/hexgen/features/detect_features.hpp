// hexgen/features/detect_features.hpp
// detect_features: finds the sharp edges of a triangle surface and builds a FeatureSet from them.
//
//   FeatureSet detect_features(const SurfaceMesh&, const FeatureOptions& = {})
// An edge with two faces is sharp when the angle between the faces' normals exceeds options.angle_degrees
// (0 = flat; the second normal is flipped when the two faces list the edge in the same direction, i.e. are
// inconsistently oriented). Edges with one face (boundary of an open surface) are features when
// options.boundary_edges, edges with three or more faces when options.non_manifold_edges; degenerate faces
// (zero area) never make an edge sharp. The edges are chained into curves with corners and patches by
// build_feature_set() (feature_set.hpp).
#pragma once
#include "feature_set.hpp"

HEXGEN_NAMESPACE_BEGIN

/// The sharp feature edges (min, max), sorted, of a surface (see the header comment).
inline std::vector<std::array<Index, 2>> detect_feature_edges(const SurfaceMesh& s, const FeatureOptions& opt = {}) {
    const detail::SurfaceEdges se = detail::surface_edges(s);
    std::vector<Vec3> normal(s.triangles.size());
    for (Index t = 0; t < s.num_triangles(); ++t) {
        const Tri& tr = s.triangles[t];
        const Vec3 nn = (s.points[tr[1]] - s.points[tr[0]]).cross(s.points[tr[2]] - s.points[tr[0]]);
        const double l = nn.norm();
        normal[t] = l > 0 ? Vec3(nn / l) : Vec3::Zero();
    }
    auto direction = [&](Index t, Index a, Index b) {  // +1 when triangle t lists a -> b
        const Tri& tr = s.triangles[t];
        for (int k = 0; k < 3; ++k)
            if (tr[k] == a && tr[(k + 1) % 3] == b) return 1;
        return -1;
    };
    const double cos_limit = std::cos(opt.angle_degrees * 3.14159265358979323846 / 180.0);
    std::vector<std::array<Index, 2>> out;
    for (std::size_t e = 0; e < se.edge.size(); ++e) {
        const Index m = se.first[e + 1] - se.first[e];
        bool sharp = false;
        if (m == 1) sharp = opt.boundary_edges;
        else if (m >= 3) sharp = opt.non_manifold_edges;
        else {
            const Index t0 = se.tris[se.first[e]], t1 = se.tris[se.first[e] + 1];
            const Vec3& n0 = normal[t0];
            Vec3 n1 = normal[t1];
            if (n0.isZero() || n1.isZero()) continue;
            const Index a = se.edge[e][0], b = se.edge[e][1];
            if (direction(t0, a, b) == direction(t1, a, b)) n1 = -n1;
            sharp = n0.dot(n1) < cos_limit;
        }
        if (sharp) out.push_back(se.edge[e]);
    }
    return out;
}

/// Detects the sharp features of a surface: curves, corners and patches.
inline FeatureSet detect_features(const SurfaceMesh& s, const FeatureOptions& opt = {}) {
    const std::vector<std::array<Index, 2>> e = detect_feature_edges(s, opt);
    return build_feature_set(s, e, {}, opt);
}

HEXGEN_NAMESPACE_END
