// hexgen-mesh: the command-line mesher. A closed triangle surface in, an adaptive all-hex mesh out.
//
//   hexgen-mesh [INPUT] -o OUTPUT [options]       (see --help)
//
// INPUT: .obj .stl .off .ply; without INPUT a built-in bumpy torus is meshed. OUTPUT format by extension:
// .vtu .vtk .msh .mesh .inp. Exit codes: 0 success, 1 bad input or failed meshing (one-line message, no
// output file written), 2 usage error.
#include <hexgen/io/read_surface.hpp>
#include <hexgen/io/write_mesh.hpp>
#include <hexgen/pipeline/builtin_surface.hpp>
#include <hexgen/pipeline/mesh.hpp>
#include <hexgen/pipeline/picture.hpp>

#include <unistd.h>

#include <charconv>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <string_view>

namespace {

const char* const usage_text =
    "usage: hexgen-mesh [INPUT] -o OUTPUT [options]\n"
    "Meshes the inside of a closed triangle surface (INPUT: .obj .stl .off .ply; without INPUT a built-in\n"
    "bumpy torus) with an adaptive, conforming all-hex mesh. OUTPUT format by extension: .vtu .vtk .msh .mesh .inp\n"
    "options:\n"
    "  -o, --output FILE      the hex mesh to write (required)\n"
    "  --tree octree|rd       tree kind (default octree)\n"
    "  --conform two|three    hanging-node removal: 2-refinement or 3-refinement (default two)\n"
    "  --max-level N          finest tree level (default: from --size)\n"
    "  --min-level N          coarsest level anywhere (default 2)\n"
    "  --error-tol E          surface error function tolerance (default 0.01)\n"
    "  --size S               finest edge relative to the bounding-box diagonal (default 0.02)\n"
    "  --size-abs S           finest edge in model units (overrides --size)\n"
    "  --buffer-layers 1|2    hex layers between core and surface (default 1)\n"
    "  --band-margin M        inner width of the finest surface band beyond the crossing cells, in finest edges (default 3)\n"
    "  --thin-levels N        extra levels for cells where the surface folds back (thin parts) (default 0)\n"
    "  --no-thin-parts        no thin-part sizing (local thickness refinement)\n"
    "  --thin-max-levels N    extra levels below the finest for thin parts, 0..6 (default 1)\n"
    "  --topology-levels N    when the core's boundary topology differs from the input's, build it again right\n"
    "                         after the core stage with the surface band up to N levels finer, 0..6 (0: off;\n"
    "                         default 1)\n"
    "  --topology-miss-reach X  before that, refine up to N levels only around the input points with no core\n"
    "                         within X finest edges (default 0: off)\n"
    "  --topology-restore     clearance keeps bridges where the input has material (homotopy-preserving\n"
    "                         thinning of the inside hexes back to the core; default: only in the retry)\n"
    "  --clearance X          buffer-zone clearance, x the largest hex edge at a vertex (default: octree 0.2 on\n"
    "                         closed manifold input, else 0.5)\n"
    "  --sharp-levels N       levels finer near sharp convex corners and creases, 0..4 (default 0)\n"
    "  --sharp-convex-only    --sharp-levels: convex corners and creases only\n"
    "  --sharp-radius X       reach of each finer sharp level, in its cells (default 4)\n"
    "  --sharp-defect RAD     angle defect above which a convex vertex is a corner (default 1.2)\n"
    "  --sharp-crease DEG     normal angle above which a convex edge is a crease (default 80)\n"
    "  --thin-local           refine only near thin parts (fewer hexes; transitions reach the surface)\n"
    "  --thin-cells-across X  cells wanted across a thin part (default 4)\n"
    "  --thin-halo X          thin-part refinement reach beyond the thin part, in finest edges (default 4)\n"
    "  --thin-margin X        --thin-local: depth of each finer level below the surface, in its cells (default 3)\n"
    "  --core-smooth N        rounds of core boundary smoothing before the projection (default: octree 10,\n"
    "                         with --features 0, with --feature-slide 10: vertices near curves slide along\n"
    "                         them, near corners stay;\n"
    "                         octree --thin-local 10, rd 5)\n"
    "  --no-smoothing         skip the quality improvement stage\n"
    "  --features none|auto|FILE  sharp features: none, detected, or a feature file (default none)\n"
    "  --feature-angle DEG    detection: dihedral angle away from flat that makes an edge sharp (default 30)\n"
    "  --feature-pillow       pillow the hexes in which a feature chain turns (default off)\n"
    "  --feature-slide        feature chain nodes slide along their curves in the smoothing, octree clearance\n"
    "                         and core smoothing with features (default off)\n"
    "  --feature-release X    --feature-slide: after the smoothing, free the sliding nodes of hexes below X and\n"
    "                         smooth again (0: never; default 0.1)\n"
    "  --feature-pillow-below X  --feature-slide: after the smoothing, pillow the hexes below X that have a\n"
    "                         feature vertex and smooth again, before the release (0: never; default 0)\n"
    "  --feature-floor-cap X  --feature-slide: the final feature moves may lower hexes above X down to X (0: off; default 0)\n"
    "  --stage tree|conform|core|final   stop after this stage (default final)\n"
    "  --threads N            worker threads (default: all cores)\n"
    "  --max-cells N          tree cell budget (default 20000000)\n"
    "  --report FILE.json     write the JSON report\n"
    "  --picture FILE.svg     write a cross-section coloured by scaled Jacobian, with the histogram\n"
    "  --plane x|y|z[=VALUE]  section plane of --picture (default z through the middle)\n"
    "  --allow-invalid        write the final mesh even when it fails validation (inverted hexes, hanging\n"
    "                         nodes, non-manifold boundary); default: refuse it (exit 1, no output written)\n"
    "  --quiet                no progress and no summary on stderr\n"
    "  --help, --version\n"
    "exit codes: 0 success, 1 bad input or failed meshing (no output written), 2 usage error\n";

struct UsageError {
    std::string message;
};

struct ProgressState {
    bool tty = false;
    std::string stage;
    std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
    int last_percent = -1;
};

bool on_progress(void* user, std::string_view stage, double fraction) {
    auto& p = *static_cast<ProgressState*>(user);
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - p.start).count();
    if (p.tty) {
        const int percent = static_cast<int>(std::clamp(fraction, 0.0, 1.0) * 100);
        if (stage == p.stage && percent == p.last_percent) return true;
        if (stage != p.stage && !p.stage.empty()) std::fputc('\n', stderr);
        p.stage = std::string(stage);
        p.last_percent = percent;
        const int width = 30, filled = percent * width / 100;
        std::fprintf(stderr, "\r%-14s [", p.stage.c_str());
        for (int i = 0; i < width; ++i) std::fputc(i < filled ? '#' : '.', stderr);
        std::fprintf(stderr, "] %3d%%  %6.2f s", percent, t);
        std::fflush(stderr);
    } else if (stage != p.stage) {
        p.stage = std::string(stage);
        std::fprintf(stderr, "hexgen-mesh: %s (%.2f s)\n", p.stage.c_str(), t);
    }
    return true;
}

template <class T>
T parse_number(std::string_view opt, std::string_view s) {
    T v{};
    const char* b = s.data();
    const char* e = s.data() + s.size();
    auto [ptr, ec] = std::from_chars(b, e, v);
    if (ec != std::errc() || ptr != e) throw UsageError{"invalid value '" + std::string(s) + "' for " + std::string(opt)};
    return v;
}

bool write_text_atomically(const std::filesystem::path& path, const std::string& text, std::string& error) {
    std::filesystem::path tmp = path;
    tmp += ".tmp";
    {
        std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
        if (!f) {
            error = path.string() + ": cannot write";
            return false;
        }
        f << text;
        f.close();
        if (!f) {
            std::error_code ec;
            std::filesystem::remove(tmp, ec);
            error = path.string() + ": write failed";
            return false;
        }
    }
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec) {
        std::filesystem::remove(tmp, ec);
        error = path.string() + ": " + ec.message();
        return false;
    }
    return true;
}

std::string lower_ext(const std::filesystem::path& p) {
    std::string e = p.extension().string();
    for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return e;
}

}  // namespace

int main(int argc, char** argv) {
    using namespace hexgen;
    MeshOptions opt;
    std::optional<std::filesystem::path> input, output, report_path, picture_path;
    PictureOptions pic;
    bool quiet = false;
    bool allow_invalid = false;
    try {
        for (int i = 1; i < argc; ++i) {
            const std::string_view a = argv[i];
            auto value = [&]() -> std::string_view {
                if (i + 1 >= argc) throw UsageError{"missing value for " + std::string(a)};
                return argv[++i];
            };
            if (a == "--help" || a == "-h") {
                std::fputs(usage_text, stdout);
                return 0;
            } else if (a == "--version") {
                std::printf("hexgen-mesh %s\n", HEXGEN_VERSION_STRING);
                return 0;
            } else if (a == "-o" || a == "--output") {
                output = std::filesystem::path(std::string(value()));
            } else if (a == "--tree") {
                const auto v = value();
                if (v == "octree") opt.tree = TreeKind::octree;
                else if (v == "rd") opt.tree = TreeKind::rd;
                else throw UsageError{"--tree must be octree or rd"};
            } else if (a == "--conform") {
                const auto v = value();
                if (v == "two") opt.conform = ConformKind::two;
                else if (v == "three") opt.conform = ConformKind::three;
                else throw UsageError{"--conform must be two or three"};
            } else if (a == "--max-level") {
                opt.max_level = parse_number<int>(a, value());
                if (opt.max_level < 0 || opt.max_level > 20) throw UsageError{"--max-level must be in [0, 20]"};
            } else if (a == "--min-level") {
                opt.min_level = parse_number<int>(a, value());
                if (opt.min_level < 0 || opt.min_level > 20) throw UsageError{"--min-level must be in [0, 20]"};
            } else if (a == "--error-tol") {
                opt.error_tol = parse_number<double>(a, value());
                if (!(opt.error_tol > 0)) throw UsageError{"--error-tol must be > 0"};
            } else if (a == "--size") {
                opt.size = parse_number<double>(a, value());
                if (!(opt.size > 0 && opt.size <= 1)) throw UsageError{"--size must be in (0, 1]"};
            } else if (a == "--size-abs") {
                opt.size_abs = parse_number<double>(a, value());
                if (!(opt.size_abs > 0)) throw UsageError{"--size-abs must be > 0"};
            } else if (a == "--buffer-layers") {
                opt.buffer_layers = parse_number<int>(a, value());
                if (opt.buffer_layers != 1 && opt.buffer_layers != 2) throw UsageError{"--buffer-layers must be 1 or 2"};
            } else if (a == "--band-margin") {
                opt.band_margin = parse_number<double>(a, value());
                if (!(opt.band_margin >= 0)) throw UsageError{"--band-margin must be >= 0"};
            } else if (a == "--thin-levels") {
                opt.thin_levels = parse_number<int>(a, value());
                if (opt.thin_levels < 0 || opt.thin_levels > 3) throw UsageError{"--thin-levels must be 0..3"};
            } else if (a == "--no-thin-parts") {
                opt.thin_parts = false;
            } else if (a == "--topology-levels") {
                opt.topology_levels = parse_number<int>(a, value());
                if (opt.topology_levels < 0 || opt.topology_levels > 6) throw UsageError{"--topology-levels must be 0..6"};
            } else if (a == "--topology-restore") {
                opt.topology_restore = true;
            } else if (a == "--topology-miss-reach") {
                opt.topology_miss_reach = parse_number<double>(a, value());
                if (!(opt.topology_miss_reach >= 0 && opt.topology_miss_reach <= 100)) throw UsageError{"--topology-miss-reach must be 0..100"};
            } else if (a == "--thin-max-levels") {
                opt.thin_max_levels = parse_number<int>(a, value());
                if (opt.thin_max_levels < 0 || opt.thin_max_levels > 6) throw UsageError{"--thin-max-levels must be 0..6"};
            } else if (a == "--thin-cells-across") {
                opt.thin_cells_across = parse_number<double>(a, value());
                if (!(opt.thin_cells_across >= 1 && opt.thin_cells_across <= 64)) throw UsageError{"--thin-cells-across must be 1..64"};
            } else if (a == "--features") {
                const std::string v(value());
                if (v == "none") opt.features.mode = MeshOptions::Features::Mode::none;
                else if (v == "auto") opt.features.mode = MeshOptions::Features::Mode::detect;
                else if (v.empty()) throw UsageError{"--features must be none, auto or a feature file"};
                else opt.features.mode = MeshOptions::Features::Mode::file, opt.features.file = v;
            } else if (a == "--feature-angle") {
                opt.features.angle_degrees = parse_number<double>(a, value());
                if (!(opt.features.angle_degrees > 0 && opt.features.angle_degrees < 180))
                    throw UsageError{"--feature-angle must be in (0, 180)"};
            } else if (a == "--feature-pillow") {
                opt.features.pillow = true;
            } else if (a == "--feature-slide") {
                opt.features.slide = true;
            } else if (a == "--feature-pillow-below") {
                opt.features.pillow_below = parse_number<double>(a, value());
                if (!(opt.features.pillow_below >= 0 && opt.features.pillow_below <= 1)) throw UsageError{"--feature-pillow-below must be 0..1"};
            } else if (a == "--feature-floor-cap") {
                opt.features.floor_cap = parse_number<double>(a, value());
                if (!(opt.features.floor_cap >= 0 && opt.features.floor_cap <= 1)) throw UsageError{"--feature-floor-cap must be 0..1"};
            } else if (a == "--feature-release") {
                opt.features.release_below = parse_number<double>(a, value());
                if (!(opt.features.release_below >= 0 && opt.features.release_below <= 1)) throw UsageError{"--feature-release must be 0..1"};
            } else if (a == "--clearance") {
                opt.clearance = parse_number<double>(a, value());
                if (!(opt.clearance >= 0 && opt.clearance <= 2)) throw UsageError{"--clearance must be 0..2"};
            } else if (a == "--sharp-levels") {
                opt.sharp_levels = parse_number<int>(a, value());
                if (opt.sharp_levels < 0 || opt.sharp_levels > 4) throw UsageError{"--sharp-levels must be 0..4"};
            } else if (a == "--sharp-convex-only") {
                opt.sharp_concave = false;
            } else if (a == "--sharp-radius") {
                opt.sharp_radius = parse_number<double>(a, value());
                if (!(opt.sharp_radius >= 0 && opt.sharp_radius <= 64)) throw UsageError{"--sharp-radius must be 0..64"};
            } else if (a == "--sharp-defect") {
                opt.sharp_corner_defect = parse_number<double>(a, value());
                if (!(opt.sharp_corner_defect >= 0 && opt.sharp_corner_defect <= 6.3)) throw UsageError{"--sharp-defect must be 0..6.3 (rad)"};
            } else if (a == "--sharp-crease") {
                opt.sharp_crease_angle = parse_number<double>(a, value());
                if (!(opt.sharp_crease_angle > 0 && opt.sharp_crease_angle <= 180)) throw UsageError{"--sharp-crease must be in (0, 180] (deg)"};
            } else if (a == "--thin-local") {
                opt.thin_local = true;
            } else if (a == "--thin-halo") {
                opt.thin_halo = parse_number<double>(a, value());
                if (!(opt.thin_halo >= 0 && opt.thin_halo <= 100)) throw UsageError{"--thin-halo must be 0..100"};
            } else if (a == "--thin-margin") {
                opt.thin_inner_margin = parse_number<double>(a, value());
                if (!(opt.thin_inner_margin >= 0 && opt.thin_inner_margin <= 100)) throw UsageError{"--thin-margin must be 0..100"};
            } else if (a == "--core-smooth") {
                opt.core_smooth_rounds = parse_number<int>(a, value());
                if (!(opt.core_smooth_rounds >= 0 && opt.core_smooth_rounds <= 100)) throw UsageError{"--core-smooth must be 0..100"};
            } else if (a == "--no-smoothing") {
                opt.smoothing = false;
            } else if (a == "--stage") {
                const auto v = value();
                if (v == "tree") opt.stop_after = MeshStage::tree;
                else if (v == "conform") opt.stop_after = MeshStage::conform;
                else if (v == "core") opt.stop_after = MeshStage::core;
                else if (v == "final") opt.stop_after = MeshStage::final;
                else throw UsageError{"--stage must be tree, conform, core or final"};
            } else if (a == "--threads") {
                opt.threads = parse_number<int>(a, value());
                if (opt.threads < 0) throw UsageError{"--threads must be >= 0"};
            } else if (a == "--max-cells") {
                opt.max_cells = parse_number<std::size_t>(a, value());
                if (opt.max_cells == 0) throw UsageError{"--max-cells must be > 0"};
            } else if (a == "--report") {
                report_path = std::filesystem::path(std::string(value()));
            } else if (a == "--picture") {
                picture_path = std::filesystem::path(std::string(value()));
            } else if (a == "--plane") {
                const std::string_view v = value();
                if (v.empty() || (v[0] != 'x' && v[0] != 'y' && v[0] != 'z') || (v.size() > 1 && v[1] != '='))
                    throw UsageError{"--plane must be x, y or z, optionally =VALUE"};
                pic.axis = v[0] - 'x';
                if (v.size() > 2) pic.value = parse_number<double>("--plane", v.substr(2));
                else if (v.size() == 2) throw UsageError{"--plane: missing value after '='"};
            } else if (a == "--allow-invalid") {
                allow_invalid = true;
            } else if (a == "--quiet" || a == "-q") {
                quiet = true;
            } else if (!a.empty() && a[0] == '-') {
                throw UsageError{"unknown option " + std::string(a)};
            } else if (!input) {
                input = std::filesystem::path(std::string(a));
            } else {
                throw UsageError{"more than one INPUT given"};
            }
        }
        if (!output) throw UsageError{"missing -o OUTPUT"};
        const std::string ext = lower_ext(*output);
        if (ext != ".vtu" && ext != ".vtk" && ext != ".msh" && ext != ".mesh" && ext != ".inp")
            throw UsageError{"unknown output extension '" + output->extension().string() + "' (use .vtu .vtk .msh .mesh .inp)"};
        if (report_path && lower_ext(*report_path) != ".json") throw UsageError{"--report must name a .json file"};
        if (picture_path && lower_ext(*picture_path) != ".svg") throw UsageError{"--picture must name a .svg file"};
        for (const auto* p : {&output, &report_path, &picture_path}) {
            if (!*p) continue;
            const auto dir = (*p)->parent_path();
            if (!dir.empty() && !std::filesystem::is_directory(dir)) {
                std::fprintf(stderr, "hexgen-mesh: error: %s: folder %s does not exist\n", (*p)->string().c_str(), dir.string().c_str());
                return 1;
            }
        }
    } catch (const UsageError& e) {
        std::fprintf(stderr, "hexgen-mesh: %s\n%s", e.message.c_str(), "try 'hexgen-mesh --help'\n");
        return 2;
    }

    ProgressState progress;
    progress.tty = isatty(fileno(stderr)) != 0;
    if (!quiet) opt.progress = Progress{&on_progress, &progress};
    try {
        const SurfaceMesh surface = input ? read_surface(*input) : builtin_surface();
        if (opt.features.mode == MeshOptions::Features::Mode::file)
            (void)FeatureStage::feature_set_of(surface, opt);  // a bad feature file fails before meshing
        MeshResult r = try_mesh(surface, opt);
        if (progress.tty && !progress.stage.empty() && !quiet) std::fputc('\n', stderr);
        r.report.input_name = input ? input->string() : "builtin bumpy torus";
        if (!r.report.ok) {
            std::fprintf(stderr, "hexgen-mesh: error: %s\n", r.report.message.c_str());
            return 1;
        }
        // never a silently wrong mesh: a final mesh that fails validation is refused unless asked for,
        // and then written with a warning that --quiet does not hide
        if (opt.stop_after == MeshStage::final && r.report.mesh_invalid()) {
            const std::string what = r.report.validity_problems.empty()
                                         ? std::to_string(r.report.quality.below_0) + " inverted hexes"
                                         : r.report.validity_problems;
            if (!allow_invalid) {
                if (!quiet) std::fputs(summary_text(r.report).c_str(), stderr);
                std::fprintf(stderr,
                             "hexgen-mesh: error: the final mesh is invalid (%s); nothing written. Try --buffer-layers 2, "
                             "a finer --size, or --allow-invalid to write it anyway\n",
                             what.c_str());
                return 1;
            }
            std::fprintf(stderr, "hexgen-mesh: WARNING: the final mesh is INVALID (%s); written because of --allow-invalid\n",
                         what.c_str());
        }
        WriteOptions wo;
        wo.threads = opt.threads;
        write_mesh(r.mesh, *output, wo);
        std::string err;
        if (report_path && !write_text_atomically(*report_path, to_json(r.report), err)) {
            std::fprintf(stderr, "hexgen-mesh: error: %s\n", err.c_str());
            return 1;
        }
        if (picture_path) {
            pic.threads = opt.threads;
            pic.title = input ? input->filename().string() : "builtin bumpy torus";
            write_picture(r.mesh, *picture_path, pic);
        }
        if (!quiet) std::fputs(summary_text(r.report).c_str(), stderr);
        return 0;
    } catch (const Error& e) {
        if (progress.tty && !progress.stage.empty() && !quiet) std::fputc('\n', stderr);
        std::fprintf(stderr, "hexgen-mesh: error: %s\n", e.what());
        return 1;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "hexgen-mesh: error: %s\n", e.what());
        return 1;
    }
}
