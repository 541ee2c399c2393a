// fig6_comparison: the paper's Fig. 6 table on decimated-max.obj (or a given closed surface): a uniform
// octree, the eyes and the nose refined once, conformed by 2-refinement + pillowing, 3-refinement and
// 3-refinement + pillowing (conform/three_refinement_comparison.hpp documents the counting).
// Usage: fig6_comparison [surface.obj] [cell_edge=9.15] [threads=1] [head_domain=1]
// (head_domain 1: the 2-refinement minimises the propagation inside the head first, ConformOptions::domain;
// 0: every split counts the same)
// (cell edge 9.15 gives about 7,500 leaves inside the head; a fourth row shows the literal all-8 rule.)
#include <cstdio>
#include <cstdlib>
#include <string>

#include <hexgen/conform/three_refinement_comparison.hpp>
#include <hexgen/io/read_surface.hpp>

int main(int argc, char** argv) {
    try {
        const std::string path = argc > 1 ? argv[1] : std::string(HEXGEN_DATA_DIR) + "/decimated-max.obj";
        const double edge = argc > 2 ? std::atof(argv[2]) : 9.15;
        const int threads = argc > 3 ? std::atoi(argv[3]) : 1;
        const bool head_domain = argc > 4 ? std::atoi(argv[4]) != 0 : true;
        const hexgen::SurfaceMesh s = hexgen::read_surface(path);
        const auto res = hexgen::refinement_comparison(s, edge, hexgen::max_planck_face_regions(), threads, true, head_domain);
        std::printf("initial head mesh: %lld hexes, %lld vertices (uniform tree of %lld leaves, cell edge %g)\n",
                    (long long)res.initial_hexes, (long long)res.initial_vertices, (long long)res.tree_leaves, edge);
        std::printf("| scheme | vertices | hexes | ratio | refined requested | refined propagated (pairing / non-manifold / balance) | min SJ | mean SJ | valid | time s |\n");
        std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
        for (const auto& r : res.rows)
            std::printf("| %s | %lld | %lld | %.2f | %lld | %lld (%lld / %lld / %lld) | %.3f | %.3f | %s | %.3f |\n", r.scheme.c_str(),
                        (long long)r.vertices, (long long)r.hexes, r.ratio, (long long)r.requested, (long long)r.propagated,
                        (long long)r.propagated_pairing, (long long)r.propagated_non_manifold, (long long)r.propagated_balance, r.min_sj, r.mean_sj,
                        r.valid ? "yes" : "NO", r.seconds);
        const auto& b = res.breakdown;
        std::printf("\n2-refinement propagation by cause (same offsets; closure without / with the pillowability rule):\n"
                    "  block rule + balance alone: %lld splits on the box, %lld in the head; full closure: %lld / %lld\n"
                    "  => the unpillowable nodes cost %lld splits on the box, %lld in the head (their octants and the block-mates)\n"
                    "  nodes the block rule alone leaves unpillowable on the coarse side: %lld (%lld at the head), "
                    "%lld of them pillowable on the refined side without a split; by refined octants:",
                    (long long)b.box_block_only, (long long)b.head_block_only, (long long)b.box_full, (long long)b.head_full,
                    (long long)(b.box_full - b.box_block_only), (long long)(b.head_full - b.head_block_only),
                    (long long)b.unpillowable_nodes, (long long)b.unpillowable_in_head, (long long)b.refined_side_pillowable);
        for (int k = 1; k < 8; ++k)
            if (b.unpillowable_by_refined_octants[k]) std::printf(" %d: %lld", k, (long long)b.unpillowable_by_refined_octants[k]);
        std::printf("\n");
        std::printf("\nhead-only counts (the paper's way: 3-refinements on the head mesh alone, the 2-refinement's output "
                    "restricted to the head; head mesh boundary a closed manifold: %s):\n", res.head_boundary_manifold ? "yes" : "no");
        std::printf("| scheme | vertices | hexes | ratio | refined propagated | valid |\n|---|---|---|---|---|---|\n");
        for (const auto& r : res.rows)
            std::printf("| %s | %lld | %lld | %.2f | %lld | %s |\n", r.scheme.c_str(), (long long)r.head_vertices, (long long)r.head_hexes,
                        r.head_ratio, (long long)r.head_propagated, r.head_valid ? "yes" : "NO");
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "fig6_comparison: %s\n", e.what());
        return 1;
    }
}
