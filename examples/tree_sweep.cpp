// tree_sweep: both trees (CubeCell octree, RhombicCell RD tree) on every closed public model, refined with the
// paper's error function (SurfaceIndex distances) and 2:1 balanced, at the max level (and, where the error
// function saturates, the tolerance) that puts the balanced leaf count nearest each target (default 1e4, 1e5,
// 1e6 leaves). Prints one table row per model, policy and target:
//   model policy target tol level leaves refined refine_s balance_s balanced B/leaf same
// leaves are after balance(), refined before; refine_s / balance_s are wall seconds of a fresh refine() at that
// level and of balance() (threads = --threads; balance is single-threaded); balanced is is_balanced(tree,
// Connect::Vertex) after balance(); B/leaf is Tree::bytes_per_leaf(); same: the fresh run has exactly the leaf
// count the level search saw. Exit status 1 if any row is not balanced or not the same.
//
// The level (and tolerance) per target comes from choose_leaf_targets (hexgen/tree/leaf_target.hpp): the
// error-function tolerance starts at 0.02 and is divided by 4 (at most --tolerances values) only where the
// refinement saturates below the target.
//
// Usage: tree_sweep [--data DIR] [--models a.obj,b.off] [--targets 1e4,1e5,1e6] [--policy cube|rd|both]
//                   [--threads N] [--tolerances K] [--csv FILE]
#include <hexgen/geometry/surface_index.hpp>
#include <hexgen/io/read_surface.hpp>
#include <hexgen/tree/criteria.hpp>
#include <hexgen/tree/cube_cell.hpp>
#include <hexgen/tree/leaf_target.hpp>
#include <hexgen/tree/rhombic_cell.hpp>
#include <hexgen/tree/tree.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

using namespace hexgen;

namespace {

const char* const closed_models[] = {"bunny.obj",   "igea.ply",      "decimated-max.obj", "armadillo.obj",
                                     "spot.obj",    "fertility.off", "fandisk.obj",       "joint.off",
                                     "anchor_dense.off", "hook.stl", "lever.stl",         "part.off",
                                     "pinion.off",  "cheese.off",    "sphere.off",        "ellipsoid.off",
                                     "cube.off",    "tetrahedron.off"};

double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::vector<std::string> split_list(const std::string& s) {
    std::vector<std::string> out;
    std::stringstream ss(s);
    std::string item;
    while (std::getline(ss, item, ','))
        if (!item.empty()) out.push_back(item);
    return out;
}

struct Row {
    std::string model, policy;
    double target = 0, tolerance = 0;
    int level = 0;
    std::size_t leaves = 0, refined = 0, predicted = 0;
    double refine_s = 0, balance_s = 0;
    bool balanced = false;
    std::size_t bytes_per_leaf = 0;
};

template <class P>
P make_policy(const Box& box) {
    if constexpr (std::is_same_v<P, CubeCell>)
        return CubeCell(box);
    else
        return RhombicCell(box);
}

template <class P>
void run_policy(const std::string& name, const SurfaceIndex& index, const std::vector<double>& targets,
                int tolerances, int threads, std::vector<Row>& rows) {
    const char* pname = std::is_same_v<P, CubeCell> ? "octree" : "rd";
    const P policy = make_policy<P>(index.bounding_box());
    const TreeOptions tree_options{.max_cells = 60'000'000, .threads = threads};
    const std::vector<LeafTargetChoice> choice =
        choose_leaf_targets(policy, index, targets, LeafTargetOptions{.tolerances = tolerances}, tree_options);
    for (const LeafTargetChoice& c : choice) {
        const int level = c.level;
        Row r;
        r.model = name;
        r.policy = pname;
        r.target = c.target;
        r.tolerance = c.tolerance;
        r.level = level;
        r.predicted = c.leaves;
        TreeOptions o = tree_options;
        o.max_level = level;
        Tree<P> tree(policy, o);
        auto t0 = std::chrono::steady_clock::now();
        tree.refine(error_function(index, {.tolerance = c.tolerance}));
        r.refine_s = seconds_since(t0);
        r.refined = tree.num_leaves();
        t0 = std::chrono::steady_clock::now();
        tree.balance();
        r.balance_s = seconds_since(t0);
        r.leaves = tree.num_leaves();
        r.balanced = is_balanced(tree, Connect::Vertex);
        r.bytes_per_leaf = Tree<P>::bytes_per_leaf();
        std::printf("%-18s %-6s %8.0e %8.5f %5d %9zu %9zu %9.3f %9.3f %8s %5zu %5s\n", r.model.c_str(),
                    r.policy.c_str(), r.target, r.tolerance, r.level, r.leaves, r.refined, r.refine_s, r.balance_s,
                    r.balanced ? "yes" : "NO", r.bytes_per_leaf, r.leaves == r.predicted ? "yes" : "NO");
        std::fflush(stdout);
        rows.push_back(r);
    }
}

}  // namespace

int main(int argc, char** argv) {
    std::string data = HEXGEN_DATA_DIR, csv, policy = "both";
    std::vector<std::string> models(std::begin(closed_models), std::end(closed_models));
    std::vector<double> targets = {1e4, 1e5, 1e6};
    int threads = 2, tolerances = 5;
    try {
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        auto value = [&]() -> std::string {
            if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
            return argv[++i];
        };
        if (a == "--data")
            data = value();
        else if (a == "--models")
            models = split_list(value());
        else if (a == "--targets") {
            targets.clear();
            for (const std::string& t : split_list(value())) targets.push_back(std::stod(t));
        } else if (a == "--policy")
            policy = value();
        else if (a == "--threads")
            threads = std::stoi(value());
        else if (a == "--tolerances")
            tolerances = std::max(1, std::stoi(value()));
        else if (a == "--csv")
            csv = value();
        else {
            std::fprintf(stderr,
                         "usage: tree_sweep [--data DIR] [--models a,b] [--targets 1e4,1e5,1e6] [--policy cube|rd|both] "
                         "[--threads N] [--tolerances K] [--csv FILE]\n");
            return 2;
        }
    }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "tree_sweep: bad arguments: %s\n", e.what());
        return 2;
    }
    if (policy != "cube" && policy != "rd" && policy != "both") {
        std::fprintf(stderr, "tree_sweep: --policy must be cube, rd or both\n");
        return 2;
    }
    std::printf("%-18s %-6s %8s %8s %5s %9s %9s %9s %9s %8s %5s %5s\n", "model", "policy", "target", "tol", "level",
                "leaves", "refined", "refine_s", "balance_s", "balanced", "B/leaf", "same");
    std::vector<Row> rows;
    int failures = 0;
    for (const std::string& name : models) {
        const std::filesystem::path path = std::filesystem::path(data) / name;
        try {
            const SurfaceIndex index(read_surface(path), SurfaceIndexOptions{.threads = threads});
            if (policy != "rd") run_policy<CubeCell>(name, index, targets, tolerances, threads, rows);
            if (policy != "cube") run_policy<RhombicCell>(name, index, targets, tolerances, threads, rows);
        } catch (const std::exception& e) {
            std::fprintf(stderr, "tree_sweep: %s: %s\n", name.c_str(), e.what());
            ++failures;
        }
    }
    for (const Row& r : rows) failures += !r.balanced || r.leaves != r.predicted;
    if (!csv.empty()) {
        std::ofstream out(csv);
        out << "model,policy,target,tolerance,level,leaves,refined_leaves,refine_s,balance_s,balanced,bytes_per_leaf,"
               "same_as_search\n";
        for (const Row& r : rows)
            out << r.model << ',' << r.policy << ',' << r.target << ',' << r.tolerance << ',' << r.level << ','
                << r.leaves << ',' << r.refined << ',' << r.refine_s << ',' << r.balance_s << ','
                << (r.balanced ? 1 : 0) << ',' << r.bytes_per_leaf << ',' << (r.leaves == r.predicted ? 1 : 0) << '\n';
    }
    return failures == 0 ? 0 : 1;
}
