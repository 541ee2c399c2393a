// Tests of feature pillowing: the shrink-set pillow (features/feature_pillow.hpp) and the turn hexes it targets.
#include <doctest/doctest.h>

#include <hexgen/conform/validate.hpp>
#include <hexgen/features/detect_features.hpp>
#include <hexgen/features/feature_pillow.hpp>

#include "../boundary/analytic_surfaces.hpp"

using namespace hexgen;

namespace {
// n x n x n unit cubes, VTK corner order, boundary computed
HexMesh grid(int n) {
    HexMesh m = hexgen_test::uniform_grid(Point(0, 0, 0), 1.0, {n, n, n});
    compute_boundary(m);
    return m;
}
Index hex_at(int n, int i, int j, int k) { return static_cast<Index>(i + n * (j + n * k)); }
void check_valid(const HexMesh& m) {
    ValidateOptions vo;
    vo.check_hanging_nodes = false;
    const MeshValidity v = validate_mesh(m, vo);
    CHECK(v.overshared_faces == 0);
    CHECK(v.misoriented_interior_faces == 0);
    CHECK(v.boundary_closed_manifold());
    CHECK(v.inverted_hexes == 0);
    CHECK(v.degenerate_hexes == 0);
    CHECK(v.volumes_match());
    for (Index h = 0; h < m.num_hexes(); ++h) CHECK(scaled_jacobian(m.corners(h)) > 0);
}
}  // namespace

TEST_CASE("pillow_shrink_set: one boundary hex gets a layer of 5 hexes, the mesh stays valid") {
    const int n = 3;
    HexMesh m = grid(n);
    const std::size_t quads0 = m.boundary.size();
    std::vector<std::uint8_t> set(m.hexes.size(), 0);
    set[hex_at(n, 1, 1, 2)] = 1;  // middle of the top face: 5 faces shared with other hexes
    const ShrinkPillowReport r = pillow_shrink_set(m, set, nullptr);
    REQUIRE(r.applied);
    CHECK(r.hexes_added == 5);
    CHECK(r.vertices_added == 8);
    CHECK(m.num_hexes() == 27 + 5);
    CHECK(m.boundary.size() == quads0 + 4);  // the hex's top quad now has a ring of 4 quads around it
    check_valid(m);
}

TEST_CASE("pillow_shrink_set: hexes touching along an edge or at a corner get separate copies (conforming)") {
    const int n = 4;
    HexMesh m = grid(n);
    std::vector<std::uint8_t> set(m.hexes.size(), 0);
    set[hex_at(n, 1, 1, 3)] = set[hex_at(n, 2, 2, 3)] = 1;  // diagonal on the top face: share one edge
    set[hex_at(n, 2, 1, 1)] = set[hex_at(n, 1, 2, 2)] = 1;  // share a vertex only... and edges with the others
    set[hex_at(n, 0, 0, 0)] = 1;                           // a corner hex: 3 shared faces
    const ShrinkPillowReport r = pillow_shrink_set(m, set, nullptr);
    REQUIRE(r.applied);
    check_valid(m);
    // the vertex shared by the two diagonal top hexes (edge between them) has one copy per hex
    Index copies_of_shared = 0;
    const Index shared = static_cast<Index>(2 + 5 * (2 + 5 * 4));  // point (2,2,4)
    for (const Index v : r.copy_of) copies_of_shared += v == shared ? 1 : 0;
    CHECK(copies_of_shared == 2);
}

TEST_CASE("pillow_shrink_set: an empty set changes nothing; a wrong-sized set is an error") {
    HexMesh m = grid(2);
    const HexMesh before = m;
    const ShrinkPillowReport r = pillow_shrink_set(m, std::vector<std::uint8_t>(m.hexes.size(), 0), nullptr);
    CHECK_FALSE(r.applied);
    CHECK(m.hexes == before.hexes);
    CHECK_THROWS_AS(pillow_shrink_set(m, std::vector<std::uint8_t>(3, 1), nullptr), Error);
}

TEST_CASE("curve_turn_hexes: a chain turning inside a boundary quad marks its hex, a straight chain does not") {
    const int n = 3;
    HexMesh m = grid(n);
    FeatureReport r;
    r.constraint.assign(m.points.size(), VertexConstraint::interior);
    r.curve_of_vertex.assign(m.points.size(), invalid_index);
    auto pid = [&](int i, int j, int k) { return static_cast<Index>(i + 4 * (j + 4 * k)); };
    // curve 0 on the top face: (0,1,3) -> (1,1,3) -> (1,2,3) turns at (1,1,3); curve 1 straight along y = 3
    for (const Index v : {pid(0, 1, 3), pid(1, 1, 3), pid(1, 2, 3)}) r.constraint[v] = VertexConstraint::curve, r.curve_of_vertex[v] = 0;
    for (const Index v : {pid(0, 3, 3), pid(1, 3, 3), pid(2, 3, 3)}) r.constraint[v] = VertexConstraint::curve, r.curve_of_vertex[v] = 1;
    const std::vector<std::uint8_t> t = curve_turn_hexes(m, r);
    CHECK(count_curve_turn_hexes(m, r) == 1);
    CHECK(t[hex_at(n, 0, 1, 2)] == 1);  // the top hex whose quad holds (0,1) (1,1) (1,2)
    // after pillowing that hex no hex has the turn
    REQUIRE(pillow_shrink_set(m, t, nullptr).applied);
    r.constraint.resize(m.points.size(), VertexConstraint::interior);
    r.curve_of_vertex.resize(m.points.size(), invalid_index);
    CHECK(count_curve_turn_hexes(m, r) == 0);
    check_valid(m);
}

TEST_CASE("preserve_features: place off finds chains without moving; given chains are kept") {
    // the box [0,3]^3 as 12 triangles and a 3x3x3 grid filling it: every box edge is a chain of 3 grid edges
    SurfaceMesh box;
    for (int i = 0; i < 8; ++i) box.points.push_back(Point(3.0 * (i & 1), 3.0 * ((i >> 1) & 1), 3.0 * ((i >> 2) & 1)));
    const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (auto& f : q) box.triangles.push_back({f[0], f[1], f[2]}), box.triangles.push_back({f[0], f[2], f[3]});
    for (Index t = 0; t < 12; ++t) box.source_polygon.push_back(t);
    const SurfaceIndex index(box);
    const FeatureSet fs = detect_features(box);
    REQUIRE(fs.curves.size() == 12);
    HexMesh m = grid(3);
    const std::vector<Point> p0 = m.points;
    PreserveOptions find;
    find.place = false;
    find.threads = 1;
    const FeatureReport r0 = preserve_features(m, index, fs, find);
    CHECK(m.points == p0);
    Index preserved = 0;
    for (const CurveChain& c : r0.chains) preserved += c.preserved && c.nodes.size() == 4 ? 1 : 0;
    CHECK(preserved == 12);
    CHECK(count_curve_turn_hexes(m, r0) == 0);  // straight chains along the box edges never turn
    // the same chains given back (with a wrong-sized set they are searched again)
    const FeatureChains given = chains_of(r0);
    PreserveOptions po;
    po.threads = 1;
    const FeatureReport r1 = preserve_features(m, index, fs, po, &given);
    for (std::size_t i = 0; i < fs.curves.size(); ++i) CHECK(r1.chains[i].nodes == r0.chains[i].nodes);
    CHECK(r1.corner_nodes == r0.corner_nodes);
    CHECK(r1.corners_matched == 8);
    CHECK(r1.max_hausdorff_relative < 1e-9);
}

TEST_CASE("pillow_shrink_set: a turn quad flattened onto the curve gets a valid layer (copies leave the curve)") {
    // chain (1,1) -> (2,1) -> (2,2) on the top face z = 4 of a 4x4x4 grid, its turn node (2,1) moved onto the
    // straight curve through (1,1) and (2,2): the turn quad's angle there is flat. Copies placed towards the
    // opposite corner along the curve would make the strip quads flat; the bisector / across-curve placement
    // gives no inverted hex.
    const int n = 4;
    HexMesh m = grid(n);
    auto pid = [&](int i, int j, int k) { return static_cast<Index>(i + 5 * (j + 5 * k)); };
    const Index u = pid(1, 1, 4), v = pid(2, 1, 4), w = pid(2, 2, 4);
    m.points[v] = Point(1.5, 1.5, 4.0);
    for (Index h = 0; h < m.num_hexes(); ++h) REQUIRE(scaled_jacobian(m.corners(h)) >= 0);
    FeatureReport r;
    r.constraint.assign(m.points.size(), VertexConstraint::interior);
    r.curve_of_vertex.assign(m.points.size(), invalid_index);
    for (const Index x : {u, v, w}) r.constraint[x] = VertexConstraint::curve, r.curve_of_vertex[x] = 0;
    r.chains.resize(1);
    r.chains[0].nodes = {u, v, w};
    r.chains[0].preserved = true;
    const std::vector<std::uint8_t> t = curve_turn_hexes(m, r);
    REQUIRE(count_curve_turn_hexes(m, r) == 1);
    CHECK(t[hex_at(n, 1, 1, 3)] == 1);
    const std::vector<Point> tangent = chain_tangents(m, r);
    CHECK(tangent[v].normalized().dot(Point(1, 1, 0).normalized()) == doctest::Approx(1.0));
    const ShrinkPillowReport pr = pillow_shrink_set(m, t, nullptr, {}, tangent);
    REQUIRE(pr.applied);
    CHECK(pr.inverted_after == 0);
    check_valid(m);
    // the chain's edges are now in two different boundary quads (strips), none holds both
    r.constraint.resize(m.points.size(), VertexConstraint::interior);
    r.curve_of_vertex.resize(m.points.size(), invalid_index);
    CHECK(count_curve_turn_hexes(m, r) == 0);
}
