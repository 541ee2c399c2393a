// Tests of undoing the moves that made new boundary contacts (and of the contact search it uses).
#include <doctest/doctest.h>

#include <hexgen/features/undo_contacts.hpp>
#include <hexgen/quality/scaled_jacobian.hpp>

using namespace hexgen;

namespace {
// two separate axis-aligned hexes (VTK order): [0,2]^3 and [2.2,3.2]x[0.5,1.5]x[0.5,1.5]
HexMesh two_hexes() {
    HexMesh m;
    auto add = [&](Point lo, double e) {
        const Index b = m.num_points();
        const int xy[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
        for (int z = 0; z < 2; ++z)
            for (const auto& c : xy) m.points.push_back(lo + Point(c[0] * e, c[1] * e, z * e));
        m.hexes.push_back({b, b + 1, b + 2, b + 3, b + 4, b + 5, b + 6, b + 7});
    };
    add(Point(0, 0, 0), 2.0);
    add(Point(2.2, 0.5, 0.5), 1.0);
    compute_boundary(m);
    return m;
}
}  // namespace

TEST_CASE("contacts of two hexes: apart, a vertex on a face (hanging), a vertex on a corner (coincident)") {
    HexMesh m = two_hexes();
    REQUIRE(m.boundary.size() == 12);
    for (Index h = 0; h < 2; ++h) REQUIRE(scaled_jacobian(m.corners(h)) > 0.99);
    CHECK(boundary_contacts(m, contact_tolerance).empty());
    // vertex 8 (2.2, 0.5, 0.5) onto the first hex's face x = 2
    m.points[8] = Point(2.0, 0.5, 0.5);
    const std::vector<BoundaryContact> c = boundary_contacts(m, contact_tolerance);
    REQUIRE(c.size() >= 1);
    CHECK(c.front().vertex == 8);
    const Quad& q = m.boundary[static_cast<std::size_t>(c.front().quad)].nodes;
    for (const Index v : q) CHECK(v < 8);
    // a second-hex vertex exactly at a first-hex corner (coincident vertex) is a contact too
    HexMesh m2 = two_hexes();
    m2.points[8] = Point(2.0, 0.0, 0.0);  // corner 1 of the first hex
    CHECK(!boundary_contacts(m2, contact_tolerance).empty());
}

TEST_CASE("undo_new_contacts puts back the moved vertices, keeps contacts that were allowed, and other moves") {
    HexMesh m = two_hexes();
    const std::vector<Point> reference = m.points;
    m.points[8] = Point(2.0, 0.5, 0.5);   // makes a contact
    m.points[14] = Point(3.3, 1.6, 1.6);  // vertex 14 of the same hex: put back too (its hex touches)
    CHECK(undo_new_contacts(m, reference, {}) >= 2);
    CHECK(boundary_contacts(m, contact_tolerance).empty());
    CHECK(m.points == reference);
    // a contact that was there before is allowed: nothing is put back
    m.points[8] = Point(2.0, 0.5, 0.5);
    const std::vector<Point> touching = m.points;
    const std::vector<BoundaryContact> allowed = boundary_contacts(m, contact_tolerance);
    m.points[14] = Point(3.3, 1.6, 1.6);
    CHECK(undo_new_contacts(m, touching, allowed) == 0);
    CHECK(m.points[14] == Point(3.3, 1.6, 1.6));
}
