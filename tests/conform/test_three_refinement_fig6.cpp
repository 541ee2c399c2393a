// Fig. 6 ordering on decimated-max.obj (coarser grid than the example to keep the suite fast): the
// 2-refinement adds fewer elements than the 3-refinement with pillowing, which adds fewer than the
// node-marking 3-refinement; all outputs valid.
#include <doctest/doctest.h>

#include <hexgen/conform/three_refinement_comparison.hpp>
#include <hexgen/io/read_surface.hpp>

#include "test_support.hpp"

TEST_CASE("fig6: 2-refinement has fewer elements than 3-refinement on the head (eyes and nose refined)") {
    const auto path = hexgen_test::data_file("decimated-max.obj");
    HEXGEN_REQUIRE_DATA(path);
    const hexgen::SurfaceMesh s = hexgen::read_surface(path);
    const auto res = hexgen::refinement_comparison(s, 12.0, hexgen::max_planck_face_regions(), 2);
    REQUIRE(res.rows.size() == 3);
    const auto& two = res.rows[0];
    const auto& three = res.rows[1];
    CHECK(res.initial_hexes > 2000);
    CHECK(two.requested > 20);
    CHECK(two.valid);
    CHECK(three.valid);
    CHECK(two.hexes < three.hexes);
    CHECK(two.vertices < three.vertices);
    CHECK(three.ratio > 1.0);
    CHECK(three.min_sj > 0.0);
    const auto& pillowed = res.rows[2];
    CHECK(pillowed.valid);
    CHECK(pillowed.min_sj > 0.05);
    CHECK(pillowed.hexes < three.hexes);  // the pillow layer replaces most of the propagation (paper: 1.39 < 1.65)
    CHECK(two.hexes < pillowed.hexes);
    MESSAGE("2-ref ratio " << two.ratio << ", 3-ref ratio " << three.ratio << ", 3-ref pillowed ratio " << res.rows[2].ratio
                           << " (valid " << res.rows[2].valid << ")");
}

TEST_CASE("fig6: the head as the closure's domain propagates no more cells in the head, output valid") {
    const auto path = hexgen_test::data_file("decimated-max.obj");
    HEXGEN_REQUIRE_DATA(path);
    const hexgen::SurfaceMesh s = hexgen::read_surface(path);
    const auto plain = hexgen::refinement_comparison(s, 12.0, hexgen::max_planck_face_regions(), 2, false, false);
    const auto head = hexgen::refinement_comparison(s, 12.0, hexgen::max_planck_face_regions(), 2, false, true);
    const auto& a = plain.rows[0];
    const auto& b = head.rows[0];
    CHECK(b.valid);
    CHECK(b.min_sj >= 0.2);
    CHECK(b.head_propagated <= a.head_propagated);
    CHECK(head.breakdown.head_full == b.head_propagated);  // the breakdown's closure is the row's
    CHECK(head.rows[1].hexes == plain.rows[1].hexes);        // the 3-refinements do not use the domain
    MESSAGE("cells propagated in the head: " << a.head_propagated << " -> " << b.head_propagated << ", on the box "
                                              << a.propagated << " -> " << b.propagated);
}
