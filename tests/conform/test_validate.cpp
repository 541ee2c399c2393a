// Tests of conform/validate.hpp: every defect the checker reports is built on purpose and must be caught,
// and clean meshes must pass.
#include <doctest/doctest.h>

#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include <hexgen/conform/validate.hpp>
#include <hexgen/core/error.hpp>

#include "test_support.hpp"

using namespace hexgen;

namespace {

/// Structured grid of nx*ny*nz unit hexes starting at `origin` with cell size h, corner points indexed
/// (i,j,k) -> i + (nx+1)*(j + (ny+1)*k) (offset by the points already in the mesh).
struct GridIds {
    Index base, nx, ny, nz;
    Index operator()(Index i, Index j, Index k) const { return base + i + (nx + 1) * (j + (ny + 1) * k); }
};
GridIds add_grid(HexMesh& m, Index nx, Index ny, Index nz, Point origin = Point::Zero(), double h = 1.0,
                 bool (*keep)(Index, Index, Index) = nullptr) {
    GridIds id{m.num_points(), nx, ny, nz};
    for (Index k = 0; k <= nz; ++k)
        for (Index j = 0; j <= ny; ++j)
            for (Index i = 0; i <= nx; ++i) m.points.push_back(origin + h * Point(i, j, k));
    for (Index k = 0; k < nz; ++k)
        for (Index j = 0; j < ny; ++j)
            for (Index i = 0; i < nx; ++i) {
                if (keep && !keep(i, j, k)) continue;
                m.hexes.push_back({id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k), id(i, j, k + 1),
                                   id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)});
            }
    return id;
}
HexMesh grid(Index nx, Index ny, Index nz) {
    HexMesh m;
    add_grid(m, nx, ny, nz);
    return m;
}
Index add_point(HexMesh& m, double x, double y, double z) {
    m.points.emplace_back(x, y, z);
    return m.num_points() - 1;
}

}  // namespace

TEST_CASE("validate: a conforming grid passes every check") {
    HexMesh m = grid(3, 4, 2);
    const MeshValidity v = validate_mesh(m);
    CHECK(v.ok());
    CHECK(v.conforming());
    CHECK(v.boundary_closed_manifold());
    CHECK(is_conforming(m));
    CHECK(v.num_hexes == 24);
    CHECK(v.boundary_faces == 2 * (3 * 4 + 4 * 2 + 3 * 2));
    CHECK(v.interior_faces == (2 * 4 * 2) + (3 * 3 * 2) + (3 * 4 * 1));
    CHECK(v.overshared_faces == 0);
    CHECK(v.hanging_nodes_checked);
    CHECK(v.hanging_nodes == 0);
    CHECK(v.coincident_vertices == 0);
    REQUIRE(v.components.size() == 1);
    CHECK(v.components[0].euler_characteristic == 2);
    CHECK(v.components[0].genus() == 0);
    CHECK(v.components[0].closed_manifold);
    CHECK(v.hex_volume == doctest::Approx(24.0).epsilon(1e-12));
    CHECK(v.enclosed_volume == doctest::Approx(24.0).epsilon(1e-12));
    CHECK(v.volumes_match());
    CHECK(v.inverted_hexes == 0);
    CHECK(v.degenerate_hexes == 0);
    CHECK(v.unused_points == 0);
    CHECK(to_text(v).find("valid\n") != std::string::npos);
    CHECK(to_json(v).rfind("{\"ok\":true,\"conforming\":true", 0) == 0);
}

TEST_CASE("validate: a 2:1 refined neighbour on a coarse hex leaves hanging nodes") {
    // coarse unit cube [0,1]^3 and four half-size hexes covering its x = 1 face; they share the 4 corners of
    // that face but not the 5 midpoints of its edges and centre, which hang.
    for (bool share_corners : {true, false}) {
        CAPTURE(share_corners);
        HexMesh m;
        GridIds c = add_grid(m, 1, 1, 1);
        GridIds f = add_grid(m, 1, 2, 2, Point(1, 0, 0), 0.5);
        if (share_corners) {
            // re-point the fine corners on x = 1 at the coarse ones
            auto remap = [&](Index from, Index to) {
                for (Hex& h : m.hexes)
                    for (Index& i : h)
                        if (i == from) i = to;
            };
            remap(f(0, 0, 0), c(1, 0, 0));
            remap(f(0, 2, 0), c(1, 1, 0));
            remap(f(0, 0, 2), c(1, 0, 1));
            remap(f(0, 2, 2), c(1, 1, 1));
        }
        const MeshValidity v = validate_mesh(m);
        CHECK_FALSE(v.conforming());
        CHECK_FALSE(v.ok());
        CHECK_FALSE(is_conforming(m));
        CHECK(v.hanging_nodes == 5);
        CHECK(v.coincident_vertices == (share_corners ? 0 : 8));  // both copies of each corner are reported
        CHECK(v.example_hanging_nodes.size() == 5);
        if (share_corners) CHECK(v.unused_points == 4);
        CHECK(v.interior_faces == 4);  // inside the fine block only
        CHECK(to_text(v).find("INVALID") != std::string::npos);
    }
}

TEST_CASE("validate: a hanging node on an edge only (offset blocks) is caught") {
    // two 1x1x1 blocks side by side, the second shifted by half a cell in y: the corners of each land on the
    // middle of the other's edges.
    HexMesh m;
    add_grid(m, 1, 1, 1);
    add_grid(m, 1, 1, 1, Point(1, 0.5, 0));
    const MeshValidity v = validate_mesh(m);
    CHECK(v.hanging_nodes == 4);  // (1,0.5,0), (1,0.5,1) on the first block's edges, (1,1,0), (1,1,1) on the second's
    CHECK_FALSE(v.conforming());
}

TEST_CASE("validate: the hanging-node search can be switched off") {
    HexMesh m;
    add_grid(m, 1, 1, 1);
    add_grid(m, 1, 1, 1, Point(1, 0.5, 0));
    ValidateOptions o;
    o.check_hanging_nodes = false;
    const MeshValidity v = validate_mesh(m, o);
    CHECK_FALSE(v.hanging_nodes_checked);
    CHECK(v.hanging_nodes == 0);
    CHECK(to_text(v).find("not checked") != std::string::npos);
}

TEST_CASE("validate: a face shared by three hexes is caught") {
    HexMesh m = grid(2, 1, 1);  // faces x = 1 shared by hex 0 and 1
    // a third hex on the x = 1 face, bent upwards in z so it is a different hex
    const Index a = 1, b = 4, c = 10, d = 7;  // x = 1 corners: (1,0,0) (1,1,0) (1,1,1) (1,0,1)
    REQUIRE(m.points[a] == Point(1, 0, 0));
    REQUIRE(m.points[b] == Point(1, 1, 0));
    REQUIRE(m.points[c] == Point(1, 1, 1));
    REQUIRE(m.points[d] == Point(1, 0, 1));
    const Index e = add_point(m, 2, 0, 2), f = add_point(m, 2, 1, 2), g = add_point(m, 2, 1, 3), h = add_point(m, 2, 0, 3);
    m.hexes.push_back({a, e, f, b, d, h, g, c});
    const MeshValidity v = validate_mesh(m);
    CHECK(v.overshared_faces == 1);
    CHECK(v.example_overshared_face_hexes == std::vector<Index>{0});
    CHECK_FALSE(v.conforming());
    CHECK_FALSE(v.ok());
}

TEST_CASE("validate: an inverted hex is caught, and so is the fold it makes with its neighbours") {
    HexMesh m = grid(3, 3, 3);
    Hex& h = m.hexes[13];  // the centre hex
    h = {h[4], h[5], h[6], h[7], h[0], h[1], h[2], h[3]};  // mirrored: inside out
    const MeshValidity v = validate_mesh(m);
    CHECK(v.inverted_hexes == 1);
    CHECK(v.example_inverted_hexes == std::vector<Index>{13});
    CHECK(v.misoriented_interior_faces == 6);
    CHECK_FALSE(v.ok());
    // one point pushed through the opposite face inverts the corner Jacobians of the hexes around it
    HexMesh p = grid(2, 2, 2);
    p.points[13] = Point(1, 1, 2.5);  // the centre point (1,1,1) pushed beyond the top
    const MeshValidity w = validate_mesh(p);
    CHECK(w.inverted_hexes >= 4);
    CHECK_FALSE(w.ok());
}

TEST_CASE("validate: two cubes touching at an edge or a vertex make a non-manifold boundary") {
    {
        HexMesh m;
        add_grid(m, 1, 1, 1);
        GridIds b = add_grid(m, 1, 1, 1, Point(1, 1, 0));
        // share the edge x = 1, y = 1: the second cube's corners (0,0,0) and (0,0,1) are the first's 3 and 7
        REQUIRE(m.points[3] == Point(1, 1, 0));
        REQUIRE(m.points[7] == Point(1, 1, 1));
        for (Index& i : m.hexes[1]) {
            if (i == b(0, 0, 0)) i = 3;
            if (i == b(0, 0, 1)) i = 7;
        }
        const MeshValidity v = validate_mesh(m);
        CHECK(v.nonmanifold_boundary_edges == 1);
        CHECK_FALSE(v.boundary_closed_manifold());
        CHECK_FALSE(v.ok());
        CHECK(v.components.size() == 1);
        CHECK_FALSE(v.components[0].closed_manifold);
    }
    {
        HexMesh m;
        add_grid(m, 1, 1, 1);
        GridIds b = add_grid(m, 1, 1, 1, Point(1, 1, 1));
        for (Index& i : m.hexes[1])
            if (i == b(0, 0, 0)) i = 7;  // share corner (1,1,1)
        const MeshValidity v = validate_mesh(m);
        CHECK(v.nonmanifold_boundary_edges == 0);
        CHECK(v.open_boundary_edges == 0);
        CHECK(v.nonmanifold_boundary_vertices == 1);
        CHECK(v.example_nonmanifold_vertices == std::vector<Index>{7});
        CHECK_FALSE(v.boundary_closed_manifold());
        CHECK_FALSE(v.ok());
    }
}

TEST_CASE("validate: a ring of hexes has Euler characteristic 0 (genus 1)") {
    HexMesh m;
    add_grid(m, 3, 3, 1, Point::Zero(), 1.0, [](Index i, Index j, Index) { return !(i == 1 && j == 1); });
    const MeshValidity v = validate_mesh(m);
    CHECK(v.ok());
    CHECK(v.num_hexes == 8);
    CHECK(v.unused_points == 0);
    REQUIRE(v.components.size() == 1);
    CHECK(v.components[0].euler_characteristic == 0);
    CHECK(v.components[0].genus() == 1);
    CHECK(v.hex_volume == doctest::Approx(8.0));
}

TEST_CASE("validate: separate blocks are separate components, each a sphere") {
    HexMesh m;
    add_grid(m, 2, 1, 1);
    add_grid(m, 1, 1, 3, Point(5, 0, 0));
    const MeshValidity v = validate_mesh(m);
    CHECK(v.ok());
    REQUIRE(v.components.size() == 2);
    CHECK(v.components[0].quads == 10);
    CHECK(v.components[1].quads == 14);
    CHECK(v.components[0].euler_characteristic == 2);
    CHECK(v.components[1].euler_characteristic == 2);
    CHECK(v.components[0].enclosed_volume == doctest::Approx(2.0));
    CHECK(v.components[1].enclosed_volume == doctest::Approx(3.0));
}

TEST_CASE("validate: hex volume and enclosed volume agree on a perturbed grid") {
    HexMesh m = grid(5, 4, 3);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-0.2, 0.2);
    for (Point& p : m.points) p += Point(u(rng), u(rng), u(rng));  // boundary points too: warped faces
    const MeshValidity v = validate_mesh(m);
    CHECK(v.ok());
    CHECK(v.volumes_match());
    CHECK(std::abs(v.hex_volume - v.enclosed_volume) <= 1e-12 * std::abs(v.hex_volume));
    CHECK(v.hex_volume == doctest::Approx(60.0).epsilon(0.1));
    // an independent check: the divergence theorem on compute_boundary's quads, with the origin at 0
    double enclosed = 0.0;
    compute_boundary(m);
    for (const BoundaryQuad& q : m.boundary) {
        Point c = Point::Zero();
        for (Index i : q.nodes) c += m.points[i] / 4.0;
        for (int i = 0; i < 4; ++i)
            enclosed += c.dot(m.points[q.nodes[i]].cross(m.points[q.nodes[(i + 1) % 4]])) / 6.0;
    }
    CHECK(enclosed == doctest::Approx(v.hex_volume).epsilon(1e-10));
    // a hole in the boundary (one hex removed at a corner) keeps the volumes equal but they differ from the
    // uncut one by exactly the removed hex
    const double removed = hex_volume(m.corners(0));
    m.hexes.erase(m.hexes.begin());
    const MeshValidity w = validate_mesh(m);
    CHECK(w.ok());
    CHECK(w.hex_volume == doctest::Approx(v.hex_volume - removed).epsilon(1e-12));
    CHECK(w.volumes_match());
}

TEST_CASE("validate: degenerate, duplicate and unused elements are counted") {
    HexMesh m = grid(2, 1, 1);
    m.points.emplace_back(9, 9, 9);  // unused
    m.hexes.push_back(m.hexes[1]);   // duplicate (rotated corner order still is the same hex)
    std::rotate(m.hexes.back().begin(), m.hexes.back().begin() + 4, m.hexes.back().end());
    const MeshValidity v = validate_mesh(m);
    CHECK(v.unused_points == 1);
    CHECK(v.duplicate_hexes == 1);
    CHECK(v.example_duplicate_hexes == std::vector<Index>{2});
    CHECK(v.overshared_faces == 1);  // the face between hex 0 and the two copies of hex 1
    CHECK_FALSE(v.conforming());

    HexMesh d = grid(1, 1, 1);
    d.hexes[0][1] = d.hexes[0][0];  // collapsed edge (repeated corner)
    MeshValidity w = validate_mesh(d);
    CHECK(w.degenerate_hexes == 1);
    CHECK(w.inverted_hexes == 0);
    CHECK_FALSE(w.ok());
    HexMesh e = grid(1, 1, 1);
    e.points[1] = e.points[0];  // same position, different index
    w = validate_mesh(e);
    CHECK(w.degenerate_hexes == 1);
    CHECK_FALSE(w.ok());
}

TEST_CASE("validate: the stored boundary list is checked against the computed boundary faces") {
    HexMesh m = grid(2, 2, 1);
    MeshValidity v = validate_mesh(m);
    CHECK(v.stored_boundary_quads == 0);
    compute_boundary(m);
    v = validate_mesh(m);
    CHECK(v.stored_boundary_quads == 16);
    CHECK(v.stored_boundary_not_boundary == 0);
    CHECK(v.stored_boundary_inward == 0);
    CHECK(v.stored_boundary_missing == 0);
    std::swap(m.boundary[0].nodes[1], m.boundary[0].nodes[3]);      // inward
    m.boundary[1] = m.boundary[2];                                  // a repeat, and boundary[1]'s face goes missing
    m.boundary.push_back({m.face(0, 3), 0, 3, 0});                  // interior face (hex 0 x = 1 side)
    std::rotate(m.boundary[3].nodes.begin(), m.boundary[3].nodes.begin() + 1, m.boundary[3].nodes.end());  // rotation is fine
    v = validate_mesh(m);
    CHECK(v.stored_boundary_quads == 17);
    CHECK(v.stored_boundary_inward == 1);
    CHECK(v.stored_boundary_not_boundary == 2);
    CHECK(v.stored_boundary_missing == 1);
    CHECK(v.ok());  // reported, not part of ok()
    CHECK(to_json(v).find("\"stored_boundary_inward\":1") != std::string::npos);
}

TEST_CASE("validate: bad indices throw hexgen::Error naming the hex; an empty mesh is not ok") {
    HexMesh m = grid(2, 1, 1);
    m.hexes[1][3] = 99;
    try {
        validate_mesh(m);
        FAIL("no throw");
    } catch (const Error& e) {
        CHECK(e.where().element == 1);
        CHECK(std::string(e.what()).find("99") != std::string::npos);
    }
    m.hexes[1][3] = -1;
    CHECK_THROWS_AS(validate_mesh(m), Error);
    const MeshValidity v = validate_mesh(HexMesh{});
    CHECK_FALSE(v.ok());
    CHECK(v.components.empty());
}

TEST_CASE("validate: the result does not depend on the thread count") {
    HexMesh m = grid(12, 10, 9);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-0.45, 0.45);
    for (Point& p : m.points) p += Point(u(rng), u(rng), u(rng));
    add_grid(m, 2, 2, 2, Point(20, 0, 0));
    add_grid(m, 2, 4, 4, Point(22, 0, 0), 0.5);  // hanging nodes
    std::string ref;
    for (int t : {1, 2, 3}) {
        ValidateOptions o;
        o.threads = t;
        const std::string j = to_json(validate_mesh(m, o));
        if (ref.empty()) ref = j;
        CHECK(j == ref);
    }
    // at x = 22 the coarse 3x3 face points coincide with 9 of the fine 5x5 ones (18 coincident); the other
    // 16 fine points hang on the coarse quads
    const MeshValidity v = validate_mesh(m);
    CHECK(v.hanging_nodes == 16);
    CHECK(v.coincident_vertices == 18);
}

// ---- cross-check on real adaptive trees: the geometric hanging-node search against an exact count by keys
#include <hexgen/tree/cube_cell.hpp>
#include <hexgen/tree/rhombic_cell.hpp>
#include <hexgen/tree/tree.hpp>

#include <set>

namespace {
/// Vertices of a 2:1 balanced leaf mesh that sit at the midpoint of a leaf edge or the centre of a leaf face
/// (exact integer keys): for a balanced tree these are exactly its hanging nodes.
std::size_t exact_hanging_nodes(const LeafMesh& lm) {
    std::set<GridKey> vertex_keys(lm.keys.begin(), lm.keys.end());
    std::set<GridKey> hanging;
    for (const Hex& h : lm.hexes) {
        auto probe = [&](std::initializer_list<int> corners) {
            GridKey s{0, 0, 0};
            for (int c : corners)
                for (int a = 0; a < 3; ++a) s[a] += lm.keys[h[c]][a];
            const std::int64_t n = static_cast<std::int64_t>(corners.size());
            for (int a = 0; a < 3; ++a) {
                if (s[a] % n != 0) return;
                s[a] /= n;
            }
            if (vertex_keys.count(s)) hanging.insert(s);
        };
        for (const auto& e : hex_topology::edges) probe({e[0], e[1]});
        for (const auto& f : hex_topology::faces) probe({f[0], f[1], f[2], f[3]});
    }
    return hanging.size();
}
template <class Policy>
void check_adaptive_tree(Policy policy, unsigned seed) {
    Tree<Policy> tree(std::move(policy), TreeOptions{.max_level = 4});
    std::mt19937 rng(seed);
    for (int round = 0; round < 3; ++round) {
        std::vector<std::int32_t> pick;
        for (std::int32_t l = 0; l < static_cast<std::int32_t>(tree.num_leaves()); ++l)
            if (rng() % 7 == 0) pick.push_back(l);
        tree.split_leaves(pick);
    }
    tree.balance(Connect::Vertex);
    const LeafMesh lm = tree.leaf_mesh();
    const std::size_t expect = exact_hanging_nodes(lm);
    const MeshValidity v = validate_mesh(to_hex_mesh(tree));
    INFO(to_text(v));
    CHECK(expect > 0);
    CHECK(v.hanging_nodes == expect);
    CHECK(v.coincident_vertices == 0);
    CHECK(v.overshared_faces == 0);
    CHECK(v.inverted_hexes == 0);
    CHECK(v.volumes_match());
    CHECK_FALSE(v.conforming());
    // the same tree refined uniformly everywhere is conforming
    Tree<Policy> flat(tree.policy(), TreeOptions{.max_level = 2});
    flat.refine_uniform(1);
    const MeshValidity w = validate_mesh(to_hex_mesh(flat));
    CHECK(w.ok());
    CHECK(w.hanging_nodes == 0);
}
}  // namespace

TEST_CASE("validate: hanging nodes of adaptive octree and rhombic-dodecahedral trees match an exact key count") {
    Box box;
    box.extend(Point(0, 0, 0));
    box.extend(Point(1, 0.8, 0.6));
    check_adaptive_tree(CubeCell(box, {.max_roots = 8}), 1);
    check_adaptive_tree(RhombicCell(box, {.target_roots = 40}), 2);
}
