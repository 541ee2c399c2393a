#include <doctest/doctest.h>

#include <hexgen/boundary/buffer_layer.hpp>
#include <hexgen/boundary/buffer_zone.hpp>
#include <hexgen/boundary/surface_topology.hpp>

#include "analytic_surfaces.hpp"
#include "test_support.hpp"

using namespace hexgen;
using namespace hexgen_test;

namespace {
/// Inside = the vertex belongs to one of the listed integer boxes of cells (distance +-1 on the unit grid).
struct CellBoxes {
    std::vector<std::array<int, 6>> boxes;  // cell ranges [x0,x1) [y0,y1) [z0,z1)
    double signed_distance(const Point& p) const {
        for (const auto& b : boxes)
            if (p.x() >= b[0] - 1e-9 && p.x() <= b[1] + 1e-9 && p.y() >= b[2] - 1e-9 && p.y() <= b[3] + 1e-9 &&
                p.z() >= b[4] - 1e-9 && p.z() <= b[5] + 1e-9)
                return -1.0;
        return 1.0;
    }
};

void check_core_is_manifold(const BufferZoneResult& z) {
    HexMesh c = z.core;
    compute_boundary(c);
    CHECK(c.boundary.size() == z.core.boundary.size());
    const SurfaceTopology t = boundary_topology(z.core);
    CHECK(t.closed);
    CHECK(t.manifold);
}
}  // namespace

TEST_CASE("buffer zone of a sphere: vertices keep eps from the surface, boundary is a closed sphere") {
    const Sphere s{{0.03, -0.02, 0.01}, 1.0};
    const double h = 0.1;
    HexMesh grid = grid_around(1.2, 1.2, 1.2, h);
    grid.cell_attributes["level"].assign(grid.hexes.size(), 3);
    const BufferZoneResult z = clear_buffer_zone(grid, s, {.threads = 2});
    REQUIRE(z.core.num_hexes() > 0);
    CHECK(z.report.core_hexes == z.core.num_hexes());
    CHECK(z.report.input_hexes == grid.num_hexes());
    CHECK(z.report.removed_near + z.report.removed_weak + z.report.removed_non_manifold + z.report.removed_small ==
          grid.num_hexes() - z.core.num_hexes());
    for (const Point& p : z.core.points) CHECK(s.signed_distance(p) < -0.5 * h + 1e-12);
    // nothing that could have been kept is missing: a hex whose vertices are all deeper than 1.5 h stays
    Index deep = 0;
    for (Index hx = 0; hx < grid.num_hexes(); ++hx) {
        bool d = true;
        for (Index v : grid.hexes[hx]) d = d && s.signed_distance(grid.points[v]) < -1.5 * h;
        deep += d;
    }
    CHECK(z.core.num_hexes() >= deep);
    check_core_is_manifold(z);
    const SurfaceTopology t = boundary_topology(z.core);
    CHECK(t.components == 1);
    CHECK(t.euler_total() == 2);
    CHECK(z.report.components == 1);
    CHECK(z.core.cell_attributes.at("level").size() == z.core.hexes.size());
    // origin maps are consistent
    for (Index i = 0; i < z.core.num_points(); ++i) CHECK(z.core.points[i] == grid.points[z.point_origin[i]]);
}

TEST_CASE("buffer zone keeps the genus of a torus and both components of two spheres") {
    SUBCASE("torus") {
        const Torus t{1.0, 0.45};
        const BufferZoneResult z = clear_buffer_zone(grid_around(1.5, 1.5, 0.5, 0.08), t);
        check_core_is_manifold(z);
        const SurfaceTopology top = boundary_topology(z.core);
        CHECK(top.components == 1);
        CHECK(top.euler_total() == 0);
    }
    SUBCASE("two spheres") {
        const TwoSpheres t;
        const BufferZoneResult z = clear_buffer_zone(grid_around(2.1, 0.9, 0.9, 0.1), t);
        check_core_is_manifold(z);
        const SurfaceTopology top = boundary_topology(z.core);
        CHECK(top.components == 2);
        CHECK(top.euler == std::vector<std::int64_t>{2, 2});
        CHECK(z.report.components == 2);
    }
}

TEST_CASE("buffer zone removes an edge pinch, a vertex pinch and a dangling hex") {
    const HexMesh grid = uniform_grid(Point(0, 0, 0), 1.0, {6, 6, 4});
    SUBCASE("two blocks touching along an edge") {
        const CellBoxes in{{{0, 2, 0, 2, 0, 2}, {2, 4, 2, 4, 0, 2}}};
        const BufferZoneResult z = clear_buffer_zone(grid, in, {.eps_factor = 0.0, .min_component_hexes = 1});
        check_core_is_manifold(z);
        CHECK(z.report.removed_non_manifold == 2);
        CHECK(z.core.num_hexes() == 14);
        CHECK(z.report.components == 2);
    }
    SUBCASE("two blocks touching at a corner") {
        const CellBoxes in{{{0, 2, 0, 2, 0, 2}, {2, 4, 2, 4, 2, 4}}};
        const BufferZoneResult z = clear_buffer_zone(grid, in, {.eps_factor = 0.0, .min_component_hexes = 1});
        check_core_is_manifold(z);
        CHECK(z.report.removed_non_manifold == 1);
        CHECK(z.core.num_hexes() == 15);
    }
    SUBCASE("a hex sticking out by one face, and a tiny component") {
        const CellBoxes in{{{0, 3, 0, 3, 0, 3}, {3, 4, 1, 2, 1, 2}, {5, 6, 0, 2, 0, 1}}};
        const BufferZoneResult z = clear_buffer_zone(grid, in, {.eps_factor = 0.0});
        check_core_is_manifold(z);
        CHECK(z.report.removed_weak == 3);  // the bump and the two-hex bar
        CHECK(z.core.num_hexes() == 27);
    }
}

namespace {
/// CellBoxes, except that one vertex is inside but closer than eps_s to the "surface" (a dent).
struct DentedBoxes {
    CellBoxes boxes;
    Point dent;
    std::vector<Point> more{};
    double signed_distance(const Point& p) const {
        bool d = (p - dent).norm() < 1e-9;
        for (const Point& q : more) d = d || (p - q).norm() < 1e-9;
        return d ? -0.1 : boxes.signed_distance(p);
    }
};
}  // namespace

TEST_CASE("buffer zone rule 5: a near vertex inside a plate cuts no tunnel, a hole of the input stays") {
    const HexMesh grid = uniform_grid(Point(0, 0, 0), 1.0, {8, 8, 4});
    const DentedBoxes plate{{{{0, 8, 0, 8, 1, 3}}}, Point(4, 4, 2)};  // 8 x 8 x 2 cells, dent in the middle
    SUBCASE("without rule 5 the 8 hexes at the dent are a hole through the plate") {
        const BufferZoneResult z = clear_buffer_zone(grid, plate, {.fill_tunnels = false});
        check_core_is_manifold(z);
        CHECK(z.core.num_hexes() == 128 - 8);
        CHECK(boundary_topology(z.core).euler_total() == 0);
        CHECK(z.report.filled_tunnels == 0);
    }
    SUBCASE("rule 5 puts them back: the core is a ball like the input") {
        const BufferZoneResult z = clear_buffer_zone(grid, plate);
        check_core_is_manifold(z);
        CHECK(z.report.filled_tunnels == 8);
        CHECK(z.core.num_hexes() == 128);
        CHECK(boundary_topology(z.core).euler_total() == 2);
    }
    SUBCASE("a real hole (vertices outside) is not filled") {
        const CellBoxes holed{{{0, 8, 0, 3, 1, 3}, {0, 8, 5, 8, 1, 3}, {0, 3, 3, 5, 1, 3}, {5, 8, 3, 5, 1, 3}}};
        const BufferZoneResult z = clear_buffer_zone(grid, holed);
        check_core_is_manifold(z);
        CHECK(z.report.filled_tunnels == 0);
        CHECK(boundary_topology(z.core).euler_total() == 0);
    }
    SUBCASE("a dent at the plate's face grows no bump") {
        const DentedBoxes top{{{{0, 8, 0, 8, 1, 3}}}, Point(4, 4, 3)};
        const BufferZoneResult z = clear_buffer_zone(grid, top);
        check_core_is_manifold(z);
        CHECK(z.report.filled_tunnels == 0);
        CHECK(boundary_topology(z.core).euler_total() == 2);
    }
}

TEST_CASE("buffer zone rule 3 fill: two dents whose holes touch along an edge leave the plate whole") {
    // the stars of (3,3,2) and (5,5,2) are two 2 x 2 holes through the plate, touching along the edge x = y = 4
    const HexMesh grid = uniform_grid(Point(0, 0, 0), 1.0, {8, 8, 4});
    const DentedBoxes plate{{{{0, 8, 0, 8, 1, 3}}}, Point(3, 3, 2), {Point(5, 5, 2)}};
    SUBCASE("deleting at the pinch keeps at least one hole") {
        const BufferZoneResult z = clear_buffer_zone(grid, plate, {.fill_tunnels = false, .fill_pinches = false});
        check_core_is_manifold(z);
        CHECK(z.report.removed_non_manifold > 0);
        CHECK(z.report.filled_pinches == 0);
        CHECK(boundary_topology(z.core).euler_total() <= 0);
    }
    SUBCASE("filling the pinch, then the tunnels, gives the input's ball") {
        const BufferZoneResult z = clear_buffer_zone(grid, plate);
        check_core_is_manifold(z);
        CHECK(z.report.removed_non_manifold == 0);
        CHECK(z.report.filled_pinches > 0);
        CHECK(z.report.filled_tunnels > 0);
        CHECK(z.core.num_hexes() == 128);
        CHECK(boundary_topology(z.core).euler_total() == 2);
    }
    SUBCASE("a pinch whose empty hexes have a corner outside is resolved by deleting, as before") {
        const CellBoxes blocks{{{0, 2, 0, 2, 0, 2}, {2, 4, 2, 4, 0, 2}}};
        const BufferZoneResult z = clear_buffer_zone(grid, blocks, {.eps_factor = 0.0, .min_component_hexes = 1});
        check_core_is_manifold(z);
        CHECK(z.report.filled_pinches == 0);
        CHECK(z.report.removed_non_manifold == 2);
    }
}

TEST_CASE("buffer zone is deterministic across thread counts") {
    const Torus t{1.0, 0.4};
    const HexMesh g = grid_around(1.5, 1.5, 0.5, 0.1);
    const BufferZoneResult a = clear_buffer_zone(g, t, {.threads = 1});
    const BufferZoneResult b = clear_buffer_zone(g, t, {.threads = 2});
    CHECK(a.hex_origin == b.hex_origin);
    CHECK(a.core.boundary.size() == b.core.boundary.size());
}

TEST_CASE("buffer layers project onto the sphere with positive hexes (1 and 2 layers)") {
    const Sphere s{{0, 0, 0}, 1.0};
    const BufferZoneResult z = clear_buffer_zone(grid_around(1.2, 1.2, 1.2, 0.125), s);
    for (int layers : {1, 2}) {
        CAPTURE(layers);
        const BufferLayerResult r = add_buffer_layers(z.core, s, {.layers = layers, .threads = 2});
        const HexMesh& m = r.mesh;
        CHECK(m.num_hexes() == z.core.num_hexes() + layers * static_cast<Index>(z.core.boundary.size()));
        CHECK(r.report.buffer_hexes == layers * static_cast<Index>(z.core.boundary.size()));
        CHECK(r.report.folded == 0);
        double vol = 0, minsj = 1;
        for (Index h = 0; h < m.num_hexes(); ++h) {
            vol += hex_volume(m.corners(h));
            minsj = std::min(minsj, scaled_jacobian(m.corners(h)));
        }
        CHECK(minsj > 0.0);
        CHECK(vol == doctest::Approx(4.0 / 3.0 * M_PI).epsilon(0.03));
        // output boundary = projected quads, outward, closed, on the sphere
        HexMesh c = m;
        compute_boundary(c);
        CHECK(c.boundary.size() == m.boundary.size());
        const SurfaceTopology t = boundary_topology(m);
        CHECK(t.manifold);
        CHECK(t.euler_total() == 2);
        Index on = 0;
        for (const auto& q : m.boundary)
            for (Index v : q.nodes) on += std::abs(m.points[v].norm() - 1.0) < 1e-9;
        CHECK(on >= static_cast<Index>(4 * m.boundary.size() * 9 / 10));
        for (const auto& q : m.boundary) {
            const Point& a = m.points[q.nodes[0]];
            Vec3 n = (m.points[q.nodes[2]] - a).cross(m.points[q.nodes[3]] - m.points[q.nodes[1]]);
            CHECK(n.dot(a) > 0);
        }
        CHECK(m.cell_attributes.at("region").size() == m.hexes.size());
    }
}

TEST_CASE("surface_topology counts components, Euler characteristic and defects") {
    // a closed octahedron and an open single triangle
    SurfaceMesh s;
    s.points = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}, {5, 0, 0}, {6, 0, 0}, {5, 1, 0}};
    s.triangles = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
    SurfaceTopology t = surface_topology(s);
    CHECK(t.components == 1);
    CHECK(t.euler_total() == 2);
    CHECK(t.manifold);
    s.triangles.push_back({6, 7, 8});
    t = surface_topology(s);
    CHECK(t.components == 2);
    CHECK(t.boundary_edges == 3);
    CHECK_FALSE(t.closed);
    CHECK(t.euler == std::vector<std::int64_t>{2, 1});
}

namespace {
/// Inside = below the plane z = top (signed distance z - top).
struct BelowPlane {
    double top = 0;
    double signed_distance(const Point& p) const { return p.z() - top; }
};
}  // namespace

TEST_CASE("buffer zone: thin transition-template hexes take the clearance of their level's plain cells") {
    // unit cubes, except three slabs 0.05 thick at x in [2, 2.15] (a template column seen from the side: its
    // middle slab has vertices that only thin hexes share); the surface is the plane z = 2.75, so the plain
    // vertices at z = 2 (0.75 inside) are within eps = 0.8 x 1 of it and go, the thin-only ones (mean edge 0.68,
    // eps 0.55) would stay as a fin unless the slabs count as cells of their level
    HexMesh m = uniform_grid(Point(0, 0, 0), 1.0, {6, 2, 4});
    const double xs[7] = {0, 1, 2, 2.05, 2.1, 2.15, 3.15};
    for (Point& p : m.points) p.x() = xs[static_cast<int>(std::lround(p.x()))];
    auto& tr = m.cell_attributes["transition"];
    m.cell_attributes["level"].assign(m.hexes.size(), 3);
    tr.assign(m.hexes.size(), 0);
    for (Index h = 0; h < m.num_hexes(); ++h) {
        double cx = 0;
        for (Index v : m.hexes[h]) cx += m.points[v].x() / 8;
        if (cx > 2 && cx < 2.15) tr[h] = 1;
    }
    const BelowPlane plane{2.75};
    auto top_of = [](const BufferZoneResult& z) {
        double t = -1;
        for (const Point& p : z.core.points) t = std::max(t, p.z());
        return t;
    };
    BufferZoneOptions o{.eps_factor = 0.8};
    const BufferZoneResult with = clear_buffer_zone(m, plane, o);
    CHECK(top_of(with) == doctest::Approx(1.0));  // the whole layer z in [1, 2] went, thin column too
    check_core_is_manifold(with);
    o.transition_level_size = false;
    const BufferZoneResult without = clear_buffer_zone(m, plane, o);
    CHECK(top_of(without) == doctest::Approx(2.0));  // the middle slab's column is left standing
    // a level without plain hexes keeps the template sizes (nothing to compare with)
    std::vector<double> size(m.hexes.size(), 0.5);
    HexMesh all = m;
    all.cell_attributes["transition"].assign(m.hexes.size(), 1);
    detail::transition_sizes_from_level(all, size);
    for (double s : size) CHECK(s == 0.5);
}
