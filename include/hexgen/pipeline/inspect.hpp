// hexgen/pipeline/inspect.hpp
// The hexgen-inspect command: a report on a triangle surface or a hex mesh file.
//
//   int inspect_main(int argc, char** argv, std::ostream& out, std::ostream& err)
//       hexgen-inspect FILE [--json] [--threads N]
//       hexgen-inspect --demo-surface OUT.off|.obj|.stl|.ply
//       hexgen-inspect --help | --version
//   SurfaceMesh demo_surface(int resolution = 24)
//       the closed surface --demo-surface writes (a rounded box, genus 0, outward, 12 n^2 triangles)
//
// Surfaces (.obj .stl .off .ply): counts, bounding box, closed, manifold, orientation, components, genus,
// degenerate and duplicate triangles, self-intersections (geometry/surface_diagnostics.hpp).
// Hex meshes (.vtu .vtk .msh .mesh .inp): counts, the scaled Jacobian / edge ratio summary with a histogram
// (quality/quality_summary.hpp) and the validity checks (conform/validate.hpp).
// The report goes to `out` (text, or one JSON object with --json); problems go to `err` as one line
// "hexgen-inspect: <file>:<line or byte>: <what>".
//
// Exit codes:
//   0  the file was read; for a surface that is all ("invalid surface" means unreadable: a surface that is
//      open, non-manifold or self-intersecting is reported, not rejected, since meshing can repair or
//      reject it later); for a hex mesh, validate_mesh(...).ok() also holds
//   1  unreadable or malformed file (hexgen::Error from a reader), or a hex mesh that is not valid
//   2  usage error: unknown option, missing or extra file, bad option value
#pragma once
#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cstdint>
#include <cmath>
#include <exception>
#include <filesystem>
#include <ostream>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "../conform/validate.hpp"
#include "../core/config.hpp"
#include "../core/error.hpp"
#include "../core/hex_mesh.hpp"
#include "../core/surface_mesh.hpp"
#include "../geometry/surface_diagnostics.hpp"
#include "../io/read_surface.hpp"
#include "../io/write_surface.hpp"
#include "../quality/quality_summary.hpp"
#if __has_include("../io/read_mesh.hpp")
#include "../io/read_mesh.hpp"
#define HEXGEN_INSPECT_HAS_READ_MESH 1
#else
#define HEXGEN_INSPECT_HAS_READ_MESH 0
#endif

HEXGEN_NAMESPACE_BEGIN

/// A closed, outward, genus-0 rounded box (superellipsoid |x/a|^4 + |y/b|^4 + |z/c|^4 = 1 with semi-axes
/// 1, 0.8, 0.6) triangulated from a cube whose faces are split into resolution x resolution quads
/// (12 * resolution^2 triangles, 6 * resolution^2 + 2 points). resolution >= 1.
inline SurfaceMesh demo_surface(int resolution = 24) {
    if (resolution < 1) throw Error("demo_surface: resolution must be at least 1");
    const int n = resolution;
    SurfaceMesh s;
    std::unordered_map<long long, Index> id;  // lattice point of the cube surface -> point index
    auto point = [&](int i, int j, int k) {
        const long long key = (static_cast<long long>(i) * (n + 1) + j) * (n + 1) + k;
        auto [it, fresh] = id.try_emplace(key, s.num_points());
        if (fresh) {
            // cube point in [-1,1]^3, pushed radially onto the superellipsoid
            Vec3 d(2.0 * i / n - 1.0, 2.0 * j / n - 1.0, 2.0 * k / n - 1.0);
            d.normalize();
            const Vec3 axes(1.0, 0.8, 0.6);
            double f = 0;
            for (int a = 0; a < 3; ++a) f += std::pow(std::abs(d[a] / axes[a]), 4.0);
            s.points.push_back(d * std::pow(f, -0.25));
        }
        return it->second;
    };
    auto lattice = [&](int axis, int side, int u, int v) {
        std::array<int, 3> c{};
        c[axis] = side * n;
        c[(axis + 1) % 3] = u;
        c[(axis + 2) % 3] = v;
        return point(c[0], c[1], c[2]);
    };
    for (int axis = 0; axis < 3; ++axis)
        for (int side = 0; side < 2; ++side)
            for (int u = 0; u < n; ++u)
                for (int v = 0; v < n; ++v) {
                    Index a = lattice(axis, side, u, v), b = lattice(axis, side, u + 1, v),
                          c = lattice(axis, side, u + 1, v + 1), d = lattice(axis, side, u, v + 1);
                    // (u, v, axis) is right-handed, so a b c d is counter-clockwise seen from +axis
                    if (side == 0) std::swap(b, d);
                    s.triangles.push_back({a, b, c});
                    s.triangles.push_back({a, c, d});
                }
    s.source_polygon.resize(s.triangles.size());
    for (std::size_t t = 0; t < s.triangles.size(); ++t) s.source_polygon[t] = static_cast<Index>(t);
    return s;
}

namespace detail {

inline std::string inspect_usage() {
    return "usage: hexgen-inspect FILE [--json] [--threads N]\n"
           "       hexgen-inspect --demo-surface OUT.off\n"
           "       hexgen-inspect --help | --version\n"
           "\n"
           "Reports on a triangle surface (.obj .stl .off .ply) or a hex mesh (.vtu .vtk .msh .mesh .inp).\n"
           "  --json           one JSON object on standard output instead of the text report\n"
           "  --threads N      worker threads (default: all hardware threads)\n"
           "  --demo-surface F write a generated closed surface (a rounded box) to F and exit\n"
           "Exit status: 0 file read (and, for a hex mesh, valid), 1 unreadable file or invalid hex mesh,\n"
           "2 usage error.\n";
}

inline std::string lower_ext(const std::filesystem::path& p) {
    std::string e = p.extension().string();
    for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return e;
}

inline std::string point_text(const Point& p) {
    return "(" + general_number(p.x(), 7) + ", " + general_number(p.y(), 7) + ", " + general_number(p.z(), 7) + ")";
}
inline std::string point_json(const Point& p) {
    return "[" + json_number(p.x()) + "," + json_number(p.y()) + "," + json_number(p.z()) + "]";
}
inline const char* yes_no(bool b) { return b ? "yes" : "no"; }

/// "file: message" for an error that does not name its file yet.
inline std::string with_file(const std::string& file, const Error& e) {
    if (!e.where().file.empty()) return e.what();
    return file + ": " + e.what();
}

inline int inspect_surface(const std::filesystem::path& path, bool json, int threads, std::ostream& out) {
    const SurfaceMesh m = read_surface(path);
    SurfaceDiagnosticsOptions o;
    o.threads = threads;
    const SurfaceDiagnostics d = diagnose_surface(m, o);
    std::string format = lower_ext(path).substr(1);
    if (json) {
        out << "{\"file\":" << json_string(path.string()) << ",\"kind\":\"surface\",\"format\":" << json_string(format)
            << ",\"valid\":true,\"diagnostics\":" << to_json(d) << "}\n";
        return 0;
    }
    std::string t;
    t += "hexgen-inspect " HEXGEN_VERSION_STRING ": " + path.string() + "\n";
    t += "surface (" + format + "): " + std::to_string(d.num_points) + " points (" +
         std::to_string(d.num_unreferenced_points) + " unreferenced, " + std::to_string(d.num_duplicate_points) +
         " at duplicate positions), " + std::to_string(d.num_triangles) + " triangles\n";
    if (!d.bounding_box.empty())
        t += "bounding box: " + point_text(d.bounding_box.lo) + " - " + point_text(d.bounding_box.hi) + ", diagonal " +
             general_number(d.bbox_diagonal, 7) + "\n";
    t += "closed: " + std::string(yes_no(d.closed)) + " (" + std::to_string(d.num_boundary_edges) + " boundary edges in " +
         std::to_string(d.num_boundary_loops) + " loops)\n";
    t += "manifold: " + std::string(yes_no(d.manifold)) + " (" + std::to_string(d.num_nonmanifold_edges) +
         " non-manifold edges, " + std::to_string(d.num_nonmanifold_vertices) + " non-manifold vertices)\n";
    t += "orientation: " + std::string(to_string(d.orientation)) + " (" + std::to_string(d.num_inconsistent_edges) +
         " inconsistent edges, signed volume " + general_number(d.signed_volume, 7) + ")\n";
    t += "components: " + std::to_string(d.num_components) + ", genus " +
         (d.genus >= 0 ? std::to_string(d.genus) : std::string("n/a (not all closed manifold)")) +
         ", Euler characteristic " + std::to_string(d.euler_characteristic) + "\n";
    for (std::size_t c = 0; c < d.components.size() && c < 10; ++c) {
        const auto& k = d.components[c];
        t += "  #" + std::to_string(c) + ": " + std::to_string(k.num_triangles) + " triangles, " +
             (k.closed ? "closed" : "open") + ", " + (k.manifold ? "manifold" : "non-manifold") +
             (k.genus >= 0 ? ", genus " + std::to_string(k.genus) : std::string()) + "\n";
    }
    if (d.components.size() > 10) t += "  ... " + std::to_string(d.components.size() - 10) + " more\n";
    t += "degenerate triangles: " + std::to_string(d.num_degenerate_triangles) +
         ", duplicate triangles: " + std::to_string(d.num_duplicate_triangles) + "\n";
    t += "self-intersecting triangle pairs: " +
         (d.self_intersections_computed ? std::to_string(d.num_self_intersecting_pairs)
                                        : std::string("not computed (work cap reached)")) +
         "\n";
    out << t;
    return 0;
}

inline int inspect_hex_mesh(const std::filesystem::path& path, bool json, int threads, std::ostream& out,
                            std::ostream& err) {
#if HEXGEN_INSPECT_HAS_READ_MESH
    ReadMeshInfo info;
    const HexMesh m = read_mesh(path, info);
    ValidateOptions vo;
    vo.threads = threads;
    const MeshValidity v = validate_mesh(m, vo);
    const QualitySummary q = summarize_quality(m, threads);
    const Box box = m.bounding_box();
    // cell attributes: name -> (min, max) over the hexes
    std::vector<std::pair<std::string, std::array<std::int64_t, 2>>> attributes;
    for (const auto& [name, values] : m.cell_attributes) {
        if (values.empty()) continue;
        const auto [lo, hi] = std::minmax_element(values.begin(), values.end());
        attributes.push_back({name, {*lo, *hi}});
    }
    if (json) {
        std::string skipped = "{";
        bool first = true;
        for (const auto& [type, count] : info.skipped_by_type) {
            if (!first) skipped += ",";
            first = false;
            skipped += json_string(type) + ":" + std::to_string(count);
        }
        skipped += "}";
        out << "{\"file\":" << json_string(path.string()) << ",\"kind\":\"hex_mesh\",\"format\":" << json_string(info.format)
            << ",\"binary\":" << (info.binary ? "true" : "false") << ",\"valid\":" << (v.ok() ? "true" : "false")
            << ",\"points\":" << m.points.size() << ",\"hexes\":" << m.hexes.size()
            << ",\"boundary_quads_in_file\":" << m.boundary.size() << ",\"skipped_cells\":" << info.skipped_cells
            << ",\"skipped_by_type\":" << skipped;
        if (!box.empty()) out << ",\"bounding_box\":{\"lo\":" << point_json(box.lo) << ",\"hi\":" << point_json(box.hi) << "}";
        out << ",\"cell_attributes\":{";
        for (std::size_t a = 0; a < attributes.size(); ++a)
            out << (a ? "," : "") << json_string(attributes[a].first) << ":{\"min\":" << attributes[a].second[0]
                << ",\"max\":" << attributes[a].second[1] << "}";
        out << "}";
        out << ",\"quality\":" << to_json(q) << ",\"validity\":" << to_json(v) << "}\n";
    } else {
        std::string t;
        t += "hexgen-inspect " HEXGEN_VERSION_STRING ": " + path.string() + "\n";
        t += "hex mesh (" + info.format + (info.binary ? ", binary" : ", text") + "): " + std::to_string(m.points.size()) +
             " points, " + std::to_string(m.hexes.size()) + " hexes, " + std::to_string(m.boundary.size()) +
             " boundary quads in the file";
        if (info.skipped_cells) {
            t += ", " + std::to_string(info.skipped_cells) + " other cells skipped (";
            bool first = true;
            for (const auto& [type, count] : info.skipped_by_type) {
                if (!first) t += ", ";
                first = false;
                t += type + " " + std::to_string(count);
            }
            t += ")";
        }
        t += "\n";
        if (!box.empty()) t += "bounding box: " + point_text(box.lo) + " - " + point_text(box.hi) + "\n";
        for (const auto& [name, range] : attributes)
            t += "cell attribute " + name + ": " + std::to_string(range[0]) + " .. " + std::to_string(range[1]) + "\n";
        t += "-- quality\n" + to_text(q) + "-- validity\n" + to_text(v);
        out << t;
    }
    if (!v.ok()) {
        err << "hexgen-inspect: " << path.string() << ": invalid hex mesh: " << validity_problems(v) << "\n";
        return 1;
    }
    return 0;
#else
    (void)json;
    (void)threads;
    (void)out;
    err << "hexgen-inspect: " << path.string() << ": reading hex meshes is not available in this build\n";
    return 1;
#endif
}

}  // namespace detail

/// The hexgen-inspect program (see the header comment); argv[0] is the program name.
inline int inspect_main(int argc, char** argv, std::ostream& out, std::ostream& err) {
    bool json = false;
    int threads = 0;
    std::string file, demo;
    bool have_demo = false;
    auto usage_error = [&](const std::string& what) {
        err << "hexgen-inspect: " << what << "\n" << detail::inspect_usage();
        return 2;
    };
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i] ? argv[i] : "";
        if (a == "--help" || a == "-h") {
            out << detail::inspect_usage();
            return 0;
        }
        if (a == "--version") {
            out << "hexgen-inspect " HEXGEN_VERSION_STRING "\n";
            return 0;
        }
        if (a == "--json") {
            json = true;
        } else if (a == "--threads" || a.rfind("--threads=", 0) == 0) {
            std::string value;
            if (a == "--threads") {
                if (i + 1 >= argc) return usage_error("--threads needs a value");
                value = argv[++i];
            } else {
                value = a.substr(10);
            }
            const auto r = std::from_chars(value.data(), value.data() + value.size(), threads);
            if (r.ec != std::errc() || r.ptr != value.data() + value.size() || threads < 0)
                return usage_error("--threads: '" + value + "' is not a thread count");
        } else if (a == "--demo-surface") {
            if (i + 1 >= argc) return usage_error("--demo-surface needs an output file");
            demo = argv[++i];
            have_demo = true;
        } else if (a.size() > 1 && a[0] == '-') {
            return usage_error("unknown option '" + a + "'");
        } else {
            if (!file.empty()) return usage_error("more than one file given ('" + file + "' and '" + a + "')");
            file = a;
        }
    }
    if (have_demo) {
        if (!file.empty()) return usage_error("--demo-surface takes no input file");
        try {
            const SurfaceMesh s = demo_surface();
            write_surface(s, demo);
            out << "wrote " << demo << ": demo surface (rounded box), " << s.points.size() << " points, "
                << s.triangles.size() << " triangles\n";
            return 0;
        } catch (const Error& e) {
            err << "hexgen-inspect: " << detail::with_file(demo, e) << "\n";
            return 1;
        } catch (const std::exception& e) {
            err << "hexgen-inspect: " << demo << ": " << e.what() << "\n";
            return 1;
        }
    }
    if (file.empty()) return usage_error("no input file");
    const std::filesystem::path path(file);
    const std::string ext = detail::lower_ext(path);
    try {
        if (ext == ".obj" || ext == ".stl" || ext == ".off" || ext == ".ply")
            return detail::inspect_surface(path, json, threads, out);
        if (ext == ".vtu" || ext == ".vtk" || ext == ".msh" || ext == ".mesh" || ext == ".inp")
            return detail::inspect_hex_mesh(path, json, threads, out, err);
        err << "hexgen-inspect: " << file << ": unknown file type '" << path.extension().string()
            << "' (surfaces: .obj .stl .off .ply; hex meshes: .vtu .vtk .msh .mesh .inp)\n";
        return 1;
    } catch (const Error& e) {
        err << "hexgen-inspect: " << detail::with_file(file, e) << "\n";
        return 1;
    } catch (const std::bad_alloc&) {
        err << "hexgen-inspect: " << file << ": out of memory\n";
        return 1;
    } catch (const std::exception& e) {
        err << "hexgen-inspect: " << file << ": " << e.what() << "\n";
        return 1;
    }
}

HEXGEN_NAMESPACE_END
