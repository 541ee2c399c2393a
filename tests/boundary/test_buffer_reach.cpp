// The reach rounds of add_buffer_layers: convex corners the closest-point projection of the core never reaches.
#include <doctest/doctest.h>

#include <hexgen/boundary/buffer_layer.hpp>
#include <hexgen/boundary/buffer_zone.hpp>
#include <hexgen/boundary/surface_topology.hpp>
#include <hexgen/geometry/surface_index.hpp>

#include "analytic_surfaces.hpp"

using namespace hexgen;
using namespace hexgen_test;

namespace {
/// Regular tetrahedron (inward: the index repairs it), corners off the grid points.
SurfaceMesh tetrahedron() {
    SurfaceMesh s;
    const Vec3 shift(0.037, 0.021, 0.013);
    for (const Point& p : {Point(1, 1, 1), Point(-1, -1, 1), Point(-1, 1, -1), Point(1, -1, -1)}) s.points.push_back(0.93 * p + shift);
    s.triangles = {{0, 1, 2}, {0, 3, 1}, {0, 2, 3}, {1, 3, 2}};
    return s;
}
/// Largest distance from the input vertices to the projected boundary quads of m.
double corner_distance(const HexMesh& m, const SurfaceMesh& in) {
    SurfaceMesh b;
    b.points = m.points;
    for (const auto& q : m.boundary) {
        b.triangles.push_back({q.nodes[0], q.nodes[1], q.nodes[2]});
        b.triangles.push_back({q.nodes[0], q.nodes[2], q.nodes[3]});
    }
    const SurfaceIndex idx(b, {.repair_orientation = false});
    double d = 0;
    for (const Point& p : in.points) d = std::max(d, (idx.closest_point(p).point - p).norm());
    return d;
}
double min_buffer_sj(const BufferLayerResult& r, Index core_hexes) {
    double w = 1;
    for (Index h = core_hexes; h < r.mesh.num_hexes(); ++h) w = std::min(w, scaled_jacobian(r.mesh.corners(h)));
    return w;
}
}  // namespace

TEST_CASE("reach rounds pull boundary vertices towards the corners of a tetrahedron, hexes stay positive") {
    const SurfaceMesh tet = tetrahedron();
    const SurfaceIndex s(tet);
    const BufferZoneResult z = clear_buffer_zone(grid_around(1.1, 1.1, 1.1, 0.1), s, {.threads = 2});
    REQUIRE(z.core.num_hexes() > 0);
    BufferLayerOptions off;
    off.reach_rounds = 0;
    off.threads = 2;
    BufferLayerOptions on = off;
    on.reach_rounds = 8;
    on.reach_factor = 0.5;  // the cut corners of this coarse grid are about one projected edge away
    const BufferLayerResult a = add_buffer_layers(z.core, s, off);
    const BufferLayerResult b = add_buffer_layers(z.core, s, on);
    CHECK(a.report.reached == 0);
    CHECK(b.report.reached > 0);
    const double da = corner_distance(a.mesh, tet), db = corner_distance(b.mesh, tet);
    CAPTURE(da);
    CAPTURE(db);
    CHECK(db < 0.97 * da);  // measured 0.249 -> 0.230
    // no buffer hex below min(threshold, what it was without the reach)
    CHECK(min_buffer_sj(b, z.core.num_hexes()) > std::min(on.reach_min_scaled_jacobian, min_buffer_sj(a, z.core.num_hexes())) - 1e-12);
    CHECK(b.report.folded <= a.report.folded);
    const SurfaceTopology t = boundary_topology(b.mesh);
    CHECK(t.closed);
    CHECK(t.manifold);
    CHECK(t.euler_total() == 2);
    // reach moves put targets onto the surface: no more vertices off it than without
    auto off_surface = [&](const HexMesh& m) {
        Index n = 0;
        for (const auto& q : m.boundary)
            for (Index v : q.nodes) n += (s.closest_point(m.points[v]).point - m.points[v]).norm() > 1e-9;
        return n;
    };
    CHECK(off_surface(b.mesh) <= off_surface(a.mesh));
    // deterministic across thread counts
    on.threads = 1;
    const BufferLayerResult c = add_buffer_layers(z.core, s, on);
    CHECK(c.report.reached == b.report.reached);
    CHECK(c.mesh.points == b.mesh.points);
}
