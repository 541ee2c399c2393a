// Shared body of the libFuzzer targets: parse bytes as one surface format, then check what a
// successful read promises (indices in range, finite points, one source polygon per triangle) and run
// diagnose_surface on it. hexgen::Error is the expected result for bad input; any other exception or
// broken invariant aborts so that libFuzzer records the input.
#pragma once
#include <hexgen/geometry/surface_diagnostics.hpp>
#include <hexgen/io/read_surface.hpp>

#include <cstdint>
#include <cstdlib>
#include <string_view>

inline int hexgen_fuzz_surface(const std::uint8_t* data, std::size_t size, std::string_view format) {
    const std::string_view bytes(reinterpret_cast<const char*>(data), size);
    try {
        const hexgen::SurfaceMesh m = hexgen::read_surface_from_memory(bytes, format, "fuzz-input");
        if (m.triangles.empty() || m.source_polygon.size() != m.triangles.size()) std::abort();
        for (const auto& t : m.triangles)
            for (hexgen::Index v : t)
                if (v < 0 || v >= m.num_points()) std::abort();
        for (const auto& p : m.points)
            if (!p.allFinite()) std::abort();
        hexgen::SurfaceDiagnosticsOptions opt;
        opt.max_intersection_work = 2'000'000;
        const auto d = hexgen::diagnose_surface(m, opt);
        if (d.num_triangles != m.num_triangles()) std::abort();
        (void)hexgen::to_json(d);
        (void)hexgen::summary_text(d);
    } catch (const hexgen::Error&) {
        // bad input, reported: fine
    }
    return 0;
}
