// Boundary self-contacts (boundary_contacts.hpp) and the reach after smoothing (surface_reach.hpp).
#include <doctest/doctest.h>

#include <hexgen/boundary/boundary_contacts.hpp>
#include <hexgen/boundary/surface_reach.hpp>
#include <hexgen/conform/validate.hpp>
#include <hexgen/geometry/surface_index.hpp>

#include "box_surface.hpp"

using namespace hexgen;
using namespace hexgen_test;

namespace {
/// n x n x n grid of hexes over [lo, hi]^3 (outward boundary), appended to m.
void add_grid(HexMesh& m, Point lo, Point hi, int n) {
    const Index base = m.num_points();
    auto id = [&](int i, int j, int k) { return base + static_cast<Index>((k * (n + 1) + j) * (n + 1) + i); };
    for (int k = 0; k <= n; ++k)
        for (int j = 0; j <= n; ++j)
            for (int i = 0; i <= n; ++i)
                m.points.push_back(lo + Vec3(double(i) / n * (hi.x() - lo.x()), double(j) / n * (hi.y() - lo.y()), double(k) / n * (hi.z() - lo.z())));
    for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i)
                m.hexes.push_back({id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k), id(i, j, k + 1), id(i + 1, j, k + 1),
                                   id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)});
}
double min_sj(const HexMesh& m) {
    double w = 1;
    for (Index h = 0; h < m.num_hexes(); ++h) w = std::min(w, hex_jacobian(m.corners(h)).scaled_jacobian);
    return w;
}
}  // namespace

TEST_CASE("boundary contacts: a block whose top touches a wider block's bottom face is found and separated") {
    HexMesh m;
    add_grid(m, Point(0, 0, 0), Point(1, 1, 1), 2);        // lower block, top at z = 1
    add_grid(m, Point(-0.5, -0.5, 1), Point(1.5, 1.5, 2), 1);  // one wide hex on top, its bottom face at z = 1
    compute_boundary(m);
    ValidateOptions vo;
    vo.threads = 1;
    const MeshValidity before = validate_mesh(m, vo);
    REQUIRE(before.hanging_nodes == 9);  // the lower block's 3 x 3 top vertices lie inside the wide bottom quad
    const auto cs = boundary_contacts(m, 1e-4, 2);
    CHECK(cs.size() == 9);
    for (const auto& c : cs) CHECK(m.points[c.vertex].z() == doctest::Approx(1.0));
    // the contact vertices move into their own hexes (down), the wide hex stays
    const Point top = m.points.back();
    const SeparateContactsReport r = separate_boundary_contacts(m, nullptr, {.threads = 2});
    CHECK(r.contacts_before == 9);
    CHECK(r.pushed >= 9);
    CHECK(r.contacts_after == 0);
    CHECK(m.points.back() == top);
    const MeshValidity after = validate_mesh(m, vo);
    CHECK(after.hanging_nodes == 0);
    CHECK(after.inverted_hexes == 0);
    CHECK(min_sj(m) > 0.5);
}

TEST_CASE("boundary contacts: a vertex moved onto another sheet goes back to its previous position") {
    HexMesh m;
    add_grid(m, Point(0, 0, 0), Point(1, 1, 0.9), 1);
    add_grid(m, Point(-0.5, -0.5, 1), Point(1.5, 1.5, 2), 1);
    compute_boundary(m);
    CHECK(boundary_contacts(m).empty());
    const std::vector<Point> previous = m.points;
    m.points[6].z() = 1.0;  // one top corner of the lower hex snapped onto the upper hex's bottom face
    REQUIRE(boundary_contacts(m).size() == 1);
    const SeparateContactsReport r = separate_boundary_contacts(m, &previous);
    CHECK(r.contacts_before == 1);
    CHECK(r.reverted == 1);
    CHECK(r.contacts_after == 0);
    CHECK(m.points[6] == previous[6]);
}

TEST_CASE("reach: a corner of the box the boundary does not reach gets a vertex, the others stay") {
    const SurfaceMesh box = box_surface(Point(0, 0, 0), Point(1, 1, 1), 3);
    const SurfaceIndex idx(box, {.threads = 1});
    HexMesh m;
    add_grid(m, Point(0, 0, 0), Point(1, 1, 1), 3);
    compute_boundary(m);
    const Index corner = m.num_points() - 1;  // (1, 1, 1)
    m.points[corner] = Point(0.9, 0.9, 0.9);  // the corner cut, as by a closest-point projection
    const std::vector<Point> before = m.points;
    const ReachReport r = reach_surface_points(m, idx, {.reach_factor = 0.1, .threads = 2});
    CHECK(r.far_before >= 1);
    CHECK(r.moves >= 1);
    CHECK(r.far_after == 0);
    CHECK(r.max_distance_after < 1e-9);
    CHECK((m.points[corner] - Point(1, 1, 1)).norm() < 1e-12);
    for (Index v = 0; v + 1 < m.num_points(); ++v) CHECK(m.points[v] == before[v]);
    CHECK(min_sj(m) > 0.99);
    // nothing left to reach: a second call does nothing
    const ReachReport again = reach_surface_points(m, idx, {.reach_factor = 0.1, .threads = 2});
    CHECK(again.far_before == 0);
    CHECK(again.moves == 0);
}

TEST_CASE("reach: settle moves boundary vertices left inside the surface back onto it, without lowering any hex") {
    const SurfaceMesh box = box_surface(Point(0, 0, 0), Point(1, 1, 1), 3);
    const SurfaceIndex idx(box, {.threads = 1});
    HexMesh m;
    add_grid(m, Point(0, 0, 0), Point(1, 1, 1), 4);
    compute_boundary(m);
    // two dents in the top face (z = 1): a vertex 0.15 below it, and one whose interior neighbour was
    // pushed down with it (as left by a guarded snap that kept them off the surface)
    auto id = [](int i, int j, int k) { return static_cast<Index>((k * 5 + j) * 5 + i); };
    m.points[id(1, 1, 4)].z() = 0.85;
    m.points[id(3, 2, 4)].z() = 0.8;
    m.points[id(3, 2, 3)].z() = 0.6;
    const double sj_before = min_sj(m);
    REQUIRE(sj_before > 0);
    ReachOptions o;
    o.threads = 2;
    o.min_scaled_jacobian = 0.3;
    const ReachReport r = reach_surface_points(m, idx, o);
    CHECK(r.off_before == 2);
    CHECK(r.settled >= 2);
    CHECK(r.off_after == 0);
    CHECK(r.off_distance_before == doctest::Approx(0.2));
    CHECK(r.off_distance_after < 1e-9);
    CHECK(m.points[id(1, 1, 4)].z() == doctest::Approx(1.0));
    CHECK(m.points[id(3, 2, 4)].z() == doctest::Approx(1.0));
    CHECK(min_sj(m) >= std::min(sj_before, 0.3));
    ValidateOptions vo;
    vo.threads = 1;
    CHECK(validate_mesh(m, vo).inverted_hexes == 0);
    // off: nothing moves
    HexMesh m2;
    add_grid(m2, Point(0, 0, 0), Point(1, 1, 1), 4);
    compute_boundary(m2);
    m2.points[id(1, 1, 4)].z() = 0.85;
    o.settle_rounds = 0;
    const ReachReport r2 = reach_surface_points(m2, idx, o);
    CHECK(r2.off_before == 0);
    CHECK(r2.settled == 0);
    CHECK(m2.points[id(1, 1, 4)].z() == doctest::Approx(0.85));
}

TEST_CASE("reach: settle with and without the relaxation never takes the mesh minimum below the bound") {
    const SurfaceMesh box = box_surface(Point(0, 0, 0), Point(1, 1, 1), 3);
    const SurfaceIndex idx(box, {.threads = 1});
    auto id = [](int i, int j, int k) { return static_cast<Index>((k * 5 + j) * 5 + i); };
    int cases = 0;
    for (double sh : {0.0, 0.05, 0.1})
        for (double dz : {0.2, 0.3, 0.4})
            for (double iz : {0.1, 0.2}) {
                // a dent in the top face, sheared sideways, its interior neighbour pushed down too
                auto make = [&] {
                    HexMesh m;
                    add_grid(m, Point(0, 0, 0), Point(1, 1, 1), 4);
                    compute_boundary(m);
                    m.points[id(2, 2, 4)] = Point(0.5 + sh, 0.5 + sh, 1 - dz);
                    m.points[id(2, 2, 3)] = Point(0.5 + 0.5 * sh, 0.5 + 0.5 * sh, 0.75 - iz);
                    return m;
                };
                HexMesh plain = make(), relaxed = make();
                const double sj0 = min_sj(plain);
                if (!(sj0 > 0)) continue;  // only meshes a snap could have left
                ++cases;
                ReachOptions o;
                o.threads = 1;
                o.rounds = 0;
                o.settle_rounds = 2;
                o.relax_sweeps = 0;
                const ReachReport a = reach_surface_points(plain, idx, o);
                o.relax_sweeps = 4;
                const ReachReport b = reach_surface_points(relaxed, idx, o);
                CAPTURE(sh);
                CAPTURE(dz);
                CAPTURE(iz);
                CHECK(a.off_before == 1);
                CHECK(b.off_distance_after <= a.off_distance_after + 1e-12);
                CHECK(min_sj(plain) >= std::min(sj0, 0.3) - 1e-12);
                CHECK(min_sj(relaxed) >= std::min(sj0, 0.3) - 1e-12);
                CHECK(min_sj(relaxed) > 0);
            }
    CHECK(cases >= 6);
}
