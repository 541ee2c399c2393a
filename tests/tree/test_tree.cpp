// Tree<CellPolicy> suite that every cell policy must pass: parent/child round trip, children tile the parent,
// neighbour symmetry, point location against brute force, balance against a brute-force pair check,
// budget / cancel guards, leaf mesh keys and to_hex_mesh.
#include <doctest/doctest.h>

#include <algorithm>
#include <random>
#include <set>

#include "test_support.hpp"
#include "tree/tree_support.hpp"

using namespace hexgen;
using hexgen_test::box_of;
using hexgen_test::make_policy;

TEST_CASE_TEMPLATE("tree: parent/child round trip and children tile the parent", P, CubeCell, RhombicCell) {
    Tree<P> tree(make_policy<P>(box_of(-1, 1), 2), TreeOptions{.max_level = 6});
    hexgen_test::SphereField sphere{Point(0.1, 0.05, -0.02), 0.7};
    tree.refine(hexgen::near_surface(sphere, 4));
    REQUIRE(tree.num_leaves() > tree.num_roots());
    CHECK(Tree<P>::bytes_per_leaf() < 32);
    std::size_t checked = 0;
    for (std::size_t h = 0; h < tree.num_leaves(); h += 7) {
        const TreeCell c = tree.cell(static_cast<std::int32_t>(h));
        if (c.level >= Tree<P>::depth) continue;
        double vol_children = 0;
        const auto pc = tree.corners(c);
        for (int i = 0; i < 8; ++i) {
            const TreeCell ch = Tree<P>::child(c, i);
            const TreeCell back = Tree<P>::parent(ch);
            CHECK(back.morton == c.morton);
            CHECK(back.root == c.root);
            CHECK(back.level == c.level);
            const auto cc = tree.corners(ch);
            vol_children += hexgen_test::volume(cc);
            CHECK(hexgen_test::volume(cc) > 0);  // positive in VTK order
            for (const auto& p : cc) CHECK(hexgen_test::inside_closed(pc, p));
        }
        CHECK(vol_children == doctest::Approx(hexgen_test::volume(pc)).epsilon(1e-12));
        if (c.level > 0) {
            const TreeCell p = Tree<P>::parent(c);
            int found = 0;
            for (int i = 0; i < 8; ++i) found += Tree<P>::child(p, i).morton == c.morton;
            CHECK(found == 1);
        }
        ++checked;
    }
    CHECK(checked > 10);
    // leaves tile the roots: total volume is preserved by refinement
    Tree<P> coarse(make_policy<P>(box_of(-1, 1), 2));
    double v0 = 0, v1 = 0;
    for (std::size_t h = 0; h < coarse.num_leaves(); ++h) v0 += hexgen_test::volume(coarse.corners(std::int32_t(h)));
    for (std::size_t h = 0; h < tree.num_leaves(); ++h) v1 += hexgen_test::volume(tree.corners(std::int32_t(h)));
    CHECK(v1 == doctest::Approx(v0).epsilon(1e-10));
    // leaves are in (root, Morton) order without overlap
    const auto leaves = tree.leaves();
    for (std::size_t i = 1; i < leaves.size(); ++i) {
        const bool ordered = leaves[i - 1].root < leaves[i].root ||
                             (leaves[i - 1].root == leaves[i].root && leaves[i - 1].morton < leaves[i].morton);
        REQUIRE(ordered);
    }
}

TEST_CASE_TEMPLATE("tree: neighbour symmetry and agreement with brute force", P, CubeCell, RhombicCell) {
    Tree<P> tree(make_policy<P>(box_of(-1, 1), 4), TreeOptions{.max_level = 5});
    hexgen_test::SphereField sphere{Point(0.2, -0.1, 0.05), 0.6};
    tree.refine(hexgen::near_surface(sphere, 3));
    tree.balance();
    const std::size_t n = tree.num_leaves();
    REQUIRE(n > 50);
    REQUIRE(n < 6000);
    for (Connect kind : {Connect::Face, Connect::Edge, Connect::Vertex}) {
        std::vector<std::vector<std::int32_t>> nb(n);
        for (std::size_t h = 0; h < n; ++h) tree.neighbours(static_cast<std::int32_t>(h), kind, nb[h]);
        std::size_t asym = 0, total = 0;
        for (std::size_t a = 0; a < n; ++a)
            for (std::int32_t b : nb[a]) {
                ++total;
                if (!std::binary_search(nb[b].begin(), nb[b].end(), static_cast<std::int32_t>(a))) ++asym;
            }
        CHECK(asym == 0);
        CHECK(total > n);
        // brute force on a sample of leaves: touching leaves (geometry in doubles) == neighbours
        const int need = hexgen_test::need_of(kind);
        std::size_t mismatches = 0;
        for (std::size_t a = 0; a < n; a += std::max<std::size_t>(1, n / 40)) {
            const auto ca = tree.corners(std::int32_t(a));
            std::vector<std::int32_t> brute;
            for (std::size_t b = 0; b < n; ++b) {
                if (b == a) continue;
                const auto cb = tree.corners(std::int32_t(b));
                const bool a_small = tree.cell(std::int32_t(a)).level >= tree.cell(std::int32_t(b)).level;
                const auto& small = a_small ? ca : cb;
                const auto& big = a_small ? cb : ca;
                int on = 0;
                for (const auto& p : small) on += hexgen_test::inside_closed(big, p, 1e-9);
                if (on >= need) brute.push_back(std::int32_t(b));
            }
            if (brute != nb[a]) ++mismatches;
        }
        CHECK(mismatches == 0);
    }
}

TEST_CASE_TEMPLATE("tree: point location agrees with brute force", P, CubeCell, RhombicCell) {
    Tree<P> tree(make_policy<P>(box_of(-1, 1), 3), TreeOptions{.max_level = 5});
    hexgen_test::TorusField torus{0.6, 0.2};
    tree.refine(hexgen::near_surface(torus, 4));
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const std::size_t n = tree.num_leaves();
    std::vector<std::array<Point, 8>> corners(n);
    for (std::size_t h = 0; h < n; ++h) corners[h] = tree.corners(std::int32_t(h));
    int found = 0;
    for (int s = 0; s < 300; ++s) {
        const Point x(u(rng), u(rng), u(rng));
        const std::int32_t h = tree.locate(x);
        REQUIRE(h >= 0);  // the box is covered
        CHECK(hexgen_test::inside_closed(corners[h], x, 1e-9));
        int containing = 0;
        for (std::size_t q = 0; q < n; ++q) containing += hexgen_test::inside_closed(corners[q], x, -1e-9);  // strict
        CHECK(containing <= 1);
        found += containing;
    }
    CHECK(found > 250);
    // far outside: no leaf
    CHECK(tree.locate(Point(100, 100, 100)) == -1);
}

TEST_CASE_TEMPLATE("tree: balance holds after balance() and fails before", P, CubeCell, RhombicCell) {
    for (Connect kind : {Connect::Face, Connect::Edge, Connect::Vertex}) {
        Tree<P> tree(make_policy<P>(box_of(-1, 1), 2), TreeOptions{.max_level = 6});
        // made-up unbalanced tree: split the leaf at a point again and again
        const Point hot(0.01, 0.02, 0.03);
        for (int l = 0; l < 5; ++l) {
            const std::int32_t h = tree.locate(hot);
            const std::int32_t hs[] = {h};
            tree.split_leaves(hs);
        }
        CHECK(tree.max_level() == 5);
        const int need = hexgen_test::need_of(kind);
        CHECK(hexgen_test::brute_force_violations(tree, need) > 0);
        CHECK_FALSE(is_balanced(tree, kind));
        const std::size_t before = tree.num_leaves();
        tree.balance(kind);
        CHECK(tree.num_leaves() > before);
        CHECK(hexgen_test::brute_force_violations(tree, need) == 0);
        CHECK(is_balanced(tree, kind));
        CHECK(tree.max_level() == 5);
        // balancing again changes nothing
        const std::size_t after = tree.num_leaves();
        tree.balance(kind);
        CHECK(tree.num_leaves() == after);
        if (kind == Connect::Vertex) {
            CHECK(is_balanced(tree, Connect::Face));
            CHECK(is_balanced(tree, Connect::Edge));
        }
    }
}

TEST_CASE_TEMPLATE("tree: adaptive balance matches brute force", P, CubeCell, RhombicCell) {
    Tree<P> tree(make_policy<P>(box_of(-1, 1), 3), TreeOptions{.max_level = std::is_same_v<P, CubeCell> ? 5 : 3});
    hexgen_test::TorusField torus{0.55, 0.15};
    tree.refine(hexgen::error_function(torus, {.tolerance = 0.02}));
    INFO("leaves " << tree.num_leaves() << " roots " << tree.num_roots());
    REQUIRE(tree.num_leaves() < 4000);
    tree.balance(Connect::Face);
    CHECK(is_balanced(tree, Connect::Face));
    CHECK(hexgen_test::brute_force_violations(tree, 4) == 0);
    tree.balance(Connect::Vertex);
    CHECK(is_balanced(tree, Connect::Vertex));
    CHECK(hexgen_test::brute_force_violations(tree, 1) == 0);
}

TEST_CASE_TEMPLATE("tree: leaf mesh keys, parents and to_hex_mesh", P, CubeCell, RhombicCell) {
    Tree<P> tree(make_policy<P>(box_of(-1, 1), 2), TreeOptions{.max_level = 4});
    hexgen_test::SphereField sphere{Point::Zero(), 0.5};
    tree.refine(hexgen::near_surface(sphere, 3));
    tree.balance();
    const LeafMesh lm = tree.leaf_mesh();
    REQUIRE(lm.num_leaves() == static_cast<Index>(tree.num_leaves()));
    CHECK(lm.max_level == tree.max_level());
    std::set<GridKey> unique(lm.keys.begin(), lm.keys.end());
    CHECK(unique.size() == lm.keys.size());
    for (Index v = 0; v < lm.num_vertices(); ++v) {
        const Point p = lm.origin + lm.unit * Point(double(lm.keys[v][0]), double(lm.keys[v][1]), double(lm.keys[v][2]));
        REQUIRE((p - lm.points[v]).norm() < 1e-12);
    }
    std::map<std::int64_t, int> family;
    for (Index c = 0; c < lm.num_leaves(); ++c) {
        const auto corners = tree.corners(lm.leaf[c]);
        for (int q = 0; q < 8; ++q) REQUIRE((lm.points[lm.hexes[c][q]] - corners[q]).norm() < 1e-9);
        CHECK(hexgen_test::volume(corners) > 0);
        CHECK(lm.level[c] == tree.cell(lm.leaf[c]).level);
        CHECK(lm.root[c] == tree.cell(lm.leaf[c]).root);
        if (lm.level[c] == 0) CHECK(lm.parent[c] == -1);
        else ++family[lm.parent[c]];
    }
    for (const auto& [id, count] : family) CHECK(count <= 8);
    // siblings share a parent id: split one leaf and its 8 children carry one id
    const HexMesh hm = to_hex_mesh(tree);
    CHECK(hm.num_hexes() == lm.num_leaves());
    CHECK(hm.num_points() == lm.num_vertices());
    REQUIRE(hm.cell_attributes.count("level"));
    REQUIRE(hm.cell_attributes.count("root"));
    CHECK(hm.cell_attributes.at("level")[0] == lm.level[0]);
}

TEST_CASE_TEMPLATE("tree: leaf_cells() agrees with the leaf mesh (corner 0 keys, levels, handles, axis cubes)", P, CubeCell, RhombicCell) {
    Tree<P> tree(make_policy<P>(box_of(-1, 1), 2), TreeOptions{.max_level = 4, .threads = 2});
    hexgen_test::SphereField sphere{Point::Zero(), 0.5};
    tree.refine(hexgen::near_surface(sphere, 3));
    tree.balance();
    const LeafCells lc = tree.leaf_cells();
    const LeafCells from_mesh = leaf_cells(tree.leaf_mesh());
    REQUIRE(lc.num_leaves() == static_cast<Index>(tree.num_leaves()));
    CHECK(lc.max_level == from_mesh.max_level);
    CHECK(lc.corner == from_mesh.corner);
    CHECK(lc.level == from_mesh.level);
    CHECK(lc.leaf == from_mesh.leaf);
    CHECK(lc.axis_cubes == from_mesh.axis_cubes);
    CHECK(lc.axis_cubes == std::is_same_v<P, CubeCell>);
}

TEST_CASE_TEMPLATE("tree: parent ids of siblings are equal and unique per family", P, CubeCell, RhombicCell) {
    Tree<P> tree(make_policy<P>(box_of(-1, 1), 2), TreeOptions{.max_level = 4});
    tree.refine_uniform(2);
    const LeafMesh lm = tree.leaf_mesh();
    std::map<std::int64_t, std::set<std::uint64_t>> children;
    for (Index c = 0; c < lm.num_leaves(); ++c) {
        const TreeCell cell = tree.cell(lm.leaf[c]);
        const TreeCell p = Tree<P>::parent(cell);
        children[lm.parent[c]].insert((std::uint64_t(p.root) << 40) ^ Tree<P>::node_code(p));
    }
    for (const auto& [id, parents] : children) CHECK(parents.size() == 1);
    CHECK(children.size() * 8 == static_cast<std::size_t>(lm.num_leaves()));
}

TEST_CASE_TEMPLATE("tree: resource guards", P, CubeCell, RhombicCell) {
    {
        Tree<P> tree(make_policy<P>(box_of(-1, 1), 1), TreeOptions{.max_level = 8, .max_cells = 5000});
        bool threw = false;
        try {
            tree.refine(MinLevel{8});
        } catch (const Error& e) {
            threw = std::string(e.what()).find("cell budget of 5000 exceeded") != std::string::npos;
        }
        CHECK(threw);
        CHECK(tree.num_leaves() <= 5000);
    }
    {
        struct Counter {
            int calls = 0;
        } counter;
        TreeOptions o;
        o.max_level = 6;
        o.progress.user = &counter;
        o.progress.callback = [](void* user, std::string_view stage, double) {
            auto* c = static_cast<Counter*>(user);
            ++c->calls;
            return !(stage == "tree.refine" && c->calls > 2);
        };
        Tree<P> tree(make_policy<P>(box_of(-1, 1), 1), o);
        CHECK_THROWS_AS(tree.refine(MinLevel{5}), Cancelled);
    }
    Tree<P> tree(make_policy<P>(box_of(-1, 1), 1));
    const std::int32_t bad[] = {static_cast<std::int32_t>(tree.num_leaves())};
    CHECK_THROWS_AS(tree.split_leaves(bad), Error);
    CHECK_THROWS_AS(Tree<P>(make_policy<P>(box_of(-1, 1), 1), TreeOptions{.max_level = 40}), Error);
}

TEST_CASE_TEMPLATE("tree: refinement is deterministic across thread counts", P, CubeCell, RhombicCell) {
    hexgen_test::TorusField torus{0.5, 0.2};
    auto run = [&](int threads) {
        Tree<P> tree(make_policy<P>(box_of(-1, 1), 2), TreeOptions{.max_level = 6, .threads = threads});
        tree.refine(any_of(error_function(torus, {.tolerance = 0.01}), thin_feature(torus, 3)));
        tree.balance();
        std::vector<std::uint64_t> sig;
        for (const auto& c : tree.leaves()) sig.push_back(c.morton ^ (std::uint64_t(c.root) << 1) ^ c.level);
        return sig;
    };
    const auto a = run(1), b = run(2);
    CHECK(a.size() > 100);
    CHECK(a == b);
}

TEST_CASE("tree: node set, packed and wide entries, growth") {
    for (int code_bits : {20, 63}) {
        detail::NodeSet set(4, code_bits, 3);
        for (std::uint64_t c = 1; c < 3000; ++c) CHECK(set.set(static_cast<std::int32_t>(c % 3), c, c % 2 ? 1 : 2));
        CHECK(set.size() == 2999);
        CHECK_FALSE(set.set(1, 1, detail::NodeSet::internal));
        CHECK(set.state(1, 1) == detail::NodeSet::internal);
        for (std::uint64_t c = 2; c < 3000; ++c) REQUIRE(set.state(static_cast<std::int32_t>(c % 3), c) == (c % 2 ? 1 : 2));
        CHECK(set.state(0, 1) == detail::NodeSet::empty);
        CHECK(set.state(2, 5000) == detail::NodeSet::empty);
    }
}

static_assert(CellPolicy<CubeCell>);
static_assert(CellPolicy<RhombicCell>);
static_assert(!CellPolicy<int>);
static_assert(sizeof(TreeCell) == 16, "16 bytes of state per leaf");

TEST_CASE_TEMPLATE("tree: leaf mesh is the same on any thread count (sharded vertex welding)", P, CubeCell, RhombicCell) {
    // above the 20,000-leaf threshold of the sharded welding; vertices in first-appearance order either way
    auto build = [](int threads) {
        Tree<P> tree(make_policy<P>(box_of(-1, 1), 2), TreeOptions{.max_level = 8, .threads = threads});
        hexgen_test::SphereField sphere{Point(0.05, -0.1, 0.02), 0.6};
        for (int level = 5; level <= 8 && tree.num_leaves() < 25000; ++level) tree.refine(hexgen::near_surface(sphere, level));
        tree.balance();
        return tree.leaf_mesh();
    };
    const LeafMesh a = build(1), b = build(2), c = build(3);
    REQUIRE(a.num_leaves() > 20000);
    for (const LeafMesh* m : {&b, &c}) {
        CHECK(m->keys == a.keys);
        CHECK(m->hexes == a.hexes);
        CHECK(m->parent == a.parent);
        CHECK(m->level == a.level);
    }
    // first appearance: each vertex id is at most one more than the largest id before it
    Index next = 0;
    bool ordered = true;
    for (const Hex& h : a.hexes)
        for (Index v : h) {
            ordered = ordered && v <= next;
            if (v == next) ++next;
        }
    CHECK(ordered);
    CHECK(next == a.num_vertices());
}
