#include <doctest/doctest.h>

#include <limits>

#include <hexgen/boundary/buffer_zone.hpp>
#include <hexgen/boundary/detail/topology_restore.hpp>
#include <hexgen/boundary/surface_topology.hpp>

#include "analytic_surfaces.hpp"

using namespace hexgen;
using namespace hexgen_test;

namespace {
/// Signed distance of a union of axis-aligned boxes (min of the boxes' distances: exact outside one box,
/// correct in sign everywhere).
struct BoxUnion {
    std::vector<std::array<Point, 2>> boxes;
    double signed_distance(const Point& p) const {
        double d = std::numeric_limits<double>::infinity();
        for (const auto& b : boxes) {
            const Point c = 0.5 * (b[0] + b[1]), e = 0.5 * (b[1] - b[0]);
            const Point q = (p - c).cwiseAbs() - e;
            const double out = q.cwiseMax(0.0).norm(), in = std::min(q.maxCoeff(), 0.0);
            d = std::min(d, out + in);
        }
        return d;
    }
};

Index grid_hex(std::array<int, 3> n, int i, int j, int k) { return static_cast<Index>(i + n[0] * (j + n[1] * k)); }
}  // namespace

TEST_CASE("simple_hex: interior, chain ends, chain middles and corners of a block") {
    const std::array<int, 3> n{5, 5, 5};
    const HexMesh m = uniform_grid(Point(0, 0, 0), 1.0, n);
    const detail::VertexHexes vh = detail::vertex_hexes(m);
    const std::vector<Index> nb = detail::face_neighbors(m, vh, 1);
    const std::vector<std::uint8_t> outer = detail::mesh_boundary_vertices(m, nb);
    std::vector<std::uint8_t> in(m.num_hexes(), 0);
    // a 3 x 3 x 3 block in the middle
    for (int i = 1; i < 4; ++i)
        for (int j = 1; j < 4; ++j)
            for (int k = 1; k < 4; ++k) in[grid_hex(n, i, j, k)] = 1;
    CHECK_FALSE(detail::simple_hex(m, vh, nb, in, outer, grid_hex(n, 2, 2, 2)));  // interior: a cavity
    CHECK(detail::simple_hex(m, vh, nb, in, outer, grid_hex(n, 1, 1, 1)));        // a corner of the block
    CHECK(detail::simple_hex(m, vh, nb, in, outer, grid_hex(n, 2, 2, 1)));        // a face centre
    // a straight chain of 5: its ends are simple, its middles are not (they would cut it)
    std::fill(in.begin(), in.end(), 0);
    for (int i = 0; i < 5; ++i) in[grid_hex(n, i, 2, 2)] = 1;
    CHECK(detail::simple_hex(m, vh, nb, in, outer, grid_hex(n, 0, 2, 2)));  // on the mesh boundary too
    CHECK(detail::simple_hex(m, vh, nb, in, outer, grid_hex(n, 4, 2, 2)));
    CHECK_FALSE(detail::simple_hex(m, vh, nb, in, outer, grid_hex(n, 2, 2, 2)));
    // a lone hex is not simple (taking it out removes a component)
    std::fill(in.begin(), in.end(), 0);
    in[grid_hex(n, 2, 2, 2)] = 1;
    CHECK_FALSE(detail::simple_hex(m, vh, nb, in, outer, grid_hex(n, 2, 2, 2)));
    // a ring of 8 around a missing centre (in the plane k = 2): no ring hex is simple, the loop would open
    std::fill(in.begin(), in.end(), 0);
    for (int i = 1; i < 4; ++i)
        for (int j = 1; j < 4; ++j)
            if (!(i == 2 && j == 2)) in[grid_hex(n, i, j, 2)] = 1;
    for (int i = 1; i < 4; ++i)
        for (int j = 1; j < 4; ++j)
            if (!(i == 2 && j == 2)) CHECK_FALSE(detail::simple_hex(m, vh, nb, in, outer, grid_hex(n, i, j, 2)));
    // two hexes meeting along an edge only are not connected: each is a component of its own
    std::fill(in.begin(), in.end(), 0);
    in[grid_hex(n, 1, 1, 2)] = in[grid_hex(n, 2, 2, 2)] = 1;
    CHECK_FALSE(detail::simple_hex(m, vh, nb, in, outer, grid_hex(n, 1, 1, 2)));
}

TEST_CASE("thin_to_anchor keeps a bridge between two anchored blocks and no more") {
    const std::array<int, 3> n{9, 5, 5};
    const HexMesh m = uniform_grid(Point(0, 0, 0), 1.0, n);
    const detail::VertexHexes vh = detail::vertex_hexes(m);
    const std::vector<Index> nb = detail::face_neighbors(m, vh, 1);
    std::vector<std::uint8_t> in(m.num_hexes(), 0), anchor(m.num_hexes(), 0);
    std::vector<Index> order;
    for (int i = 1; i < 8; ++i)
        for (int j = 1; j < 4; ++j)
            for (int k = 1; k < 4; ++k) {
                const Index h = grid_hex(n, i, j, k);
                in[h] = 1;
                if (i == 1 || i == 7) anchor[h] = 1;
                else order.push_back(h);
            }
    const Index out = detail::thin_to_anchor(m, vh, nb, in, anchor, std::span<const Index>(order), 64);
    Index left = 0;
    for (Index h : order) left += in[h];
    CHECK(out + left == static_cast<Index>(order.size()));
    CHECK(left >= 5);  // a path through the 5 slabs between the blocks
    CHECK(left < 15);  // thinned: far fewer than the 45 hexes of the bar
    // the kept set is one solid with a sphere for boundary (the anchor alone: two)
    HexMesh kept;
    kept.points = m.points;
    for (Index h = 0; h < m.num_hexes(); ++h)
        if (in[h]) kept.hexes.push_back(m.hexes[h]);
    compute_boundary(kept);
    const SurfaceTopology t = boundary_topology(kept);
    CHECK(t.components == 1);
    CHECK(t.euler_total() == 2);
}

TEST_CASE("buffer zone rule 6: a handle whose bar is thinner than the clearance keeps a bridge") {
    // a U of thick bars closed by a thin bar (0.06 thick against cells of 0.1, eps 0.05): a loop, boundary chi 0;
    // the plain clearance cuts the thin bar (chi 2), the restoration keeps a one-cell bridge through it
    const double h = 0.1;
    BoxUnion s;
    s.boxes.push_back({Point(-0.8, -0.8, -0.3), Point(-0.3, 0.8, 0.3)});  // left
    s.boxes.push_back({Point(0.3, -0.8, -0.3), Point(0.8, 0.8, 0.3)});    // right
    s.boxes.push_back({Point(-0.8, -0.8, -0.3), Point(0.8, -0.3, 0.3)});  // bottom
    s.boxes.push_back({Point(-0.8, 0.62, -0.03), Point(0.8, 0.68, 0.03)});  // the thin top bar, through cell centres
    const HexMesh grid = grid_around(1.0, 1.0, 0.55, h);  // cell centres at z = 0
    const BufferZoneResult plain = clear_buffer_zone(grid, s, {.threads = 2});
    const SurfaceTopology tp = boundary_topology(plain.core);
    CHECK(tp.manifold);
    CHECK(tp.components == 1);
    CHECK(tp.euler_total() == 2);
    CHECK(plain.report.restored == 0);
    const BufferZoneResult r = clear_buffer_zone(grid, s, {.restore_topology = true, .threads = 2});
    const SurfaceTopology tr = boundary_topology(r.core);
    CHECK(tr.manifold);
    CHECK(tr.components == 1);
    CHECK(tr.euler_total() == 0);
    CHECK(r.report.restore_candidates > 0);
    CHECK(r.report.restored > 0);
    CHECK(r.report.restored_kept == r.core.num_hexes() - plain.core.num_hexes());
    CHECK(r.report.restored_kept < 20);  // a bridge across the 6 cells of the gap, not the whole bar band
    // every hex of the core has its centroid inside
    for (Index hx = 0; hx < r.core.num_hexes(); ++hx) CHECK(s.signed_distance(detail::hex_centroid(r.core, hx)) < 0);
}
