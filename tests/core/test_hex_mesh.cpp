#include <hexgen/core/error.hpp>
#include <hexgen/core/hex_mesh.hpp>

#include "test_support.hpp"

using namespace hexgen;

TEST_CASE("compute_boundary finds the 6 outward faces of one hex and 10 of two") {
    HexMesh m;
    for (int k = 0; k < 2; ++k)
        for (int j = 0; j < 2; ++j)
            for (int i = 0; i < 3; ++i) m.points.emplace_back(i, j, k);
    auto id = [](int i, int j, int k) { return i + 3 * (j + 2 * k); };
    m.hexes.push_back({id(0, 0, 0), id(1, 0, 0), id(1, 1, 0), id(0, 1, 0), id(0, 0, 1), id(1, 0, 1), id(1, 1, 1), id(0, 1, 1)});
    compute_boundary(m);
    CHECK(m.boundary.size() == 6);
    m.hexes.push_back({id(1, 0, 0), id(2, 0, 0), id(2, 1, 0), id(1, 1, 0), id(1, 0, 1), id(2, 0, 1), id(2, 1, 1), id(1, 1, 1)});
    compute_boundary(m);
    CHECK(m.boundary.size() == 10);
    // every boundary quad is outward: its normal points away from its hex's centre
    for (const auto& q : m.boundary) {
        Point c = Point::Zero();
        for (Index v : m.hexes[q.hex]) c += m.points[v] / 8.0;
        const Point& a = m.points[q.nodes[0]];
        Vec3 n = (m.points[q.nodes[1]] - a).cross(m.points[q.nodes[3]] - a);
        CHECK(n.dot(a - c) > 0);
    }
}

TEST_CASE("Error formats file, line, byte offset and element") {
    CHECK(std::string(Error("bad index", {"a.obj", 12, -1, -1}).what()) == "a.obj:12: bad index");
    CHECK(std::string(Error("truncated", {"b.stl", -1, 84, 3}).what()) == "b.stl: byte 84: truncated (element 3)");
    CHECK(std::string(Error("plain").what()) == "plain");
}
