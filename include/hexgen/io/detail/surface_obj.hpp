// hexgen/io/detail/surface_obj.hpp
// Wavefront OBJ surface reader: "v x y z [w | r g b]" vertices and "f" polygons (fan-triangulated,
// SurfaceMesh::source_polygon = polygon id). Face corners may be "v", "v/vt", "v/vt/vn" or "v//vn";
// negative indices count back from the current vertex count. vt/vn/vp/g/o/s/usemtl/mtllib/l/p lines,
// '#' comments, blank lines, CRLF and "\" line continuations are accepted; other statements are ignored.
// Errors (index 0, out of range, bad numbers, NaN/Inf, < 3 corners) name the file and the line.
#pragma once
#include <string>
#include <string_view>
#include <vector>

#include "surface_common.hpp"
#include "text_scanner.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail {

inline SurfaceMesh parse_obj(std::string_view bytes, std::string_view name) {
    SurfaceMesh m;
    TextScanner s(bytes, name);
    s.line_continuation = true;
    // cheap size estimate: ~30 bytes per vertex line, 2 triangles per vertex
    const std::size_t guess = bytes.size() / 90;
    m.points.reserve(guess);
    m.triangles.reserve(2 * guess);
    m.source_polygon.reserve(2 * guess);
    std::vector<Index> poly;
    Index polygon = 0;
    while (!s.eof()) {
        s.skip_blanks();
        const char c = s.peek();
        if (c == '\n' || s.eof()) {
            s.next_line();
            continue;
        }
        const char c1 = s.peek(1);
        const bool end1 = (c1 == ' ' || c1 == '\t');
        if (c == 'v' && end1) {
            s.advance(1);
            double x = s.read_double("vertex x"), y = s.read_double("vertex y"), z = s.read_double("vertex z");
            if (!finite3(x, y, z))
                s.fail("vertex coordinate is not finite (NaN or Inf)", static_cast<std::int64_t>(m.points.size()));
            if (m.points.size() >= static_cast<std::size_t>(max_index_count)) s.fail("too many vertices");
            m.points.emplace_back(x, y, z);
            s.next_line();  // optional w or colour values
        } else if (c == 'f' && end1) {
            s.advance(1);
            poly.clear();
            const std::int64_t nv = static_cast<std::int64_t>(m.points.size());
            while (!s.at_eol() && s.peek() != '#') {
                std::int64_t idx;
                if (!s.parse_int(idx, true)) s.fail("expected a vertex index in face" + s.describe_here(), polygon);
                if (idx == 0) s.fail("face index 0 is invalid (OBJ indices are 1-based)", polygon);
                const std::int64_t v = idx > 0 ? idx - 1 : nv + idx;
                if (v < 0 || v >= nv)
                    s.fail("face index " + std::to_string(idx) + " is out of range (" + std::to_string(nv) +
                               " vertices defined so far)",
                           polygon);
                poly.push_back(static_cast<Index>(v));
                // skip "/vt", "/vt/vn", "//vn"
                while (!s.eof() && !TextScanner::is_space(s.peek())) s.advance(1);
            }
            if (poly.size() < 3)
                s.fail("face with " + std::to_string(poly.size()) + " vertices (at least 3 needed)", polygon);
            add_fan(m, poly.data(), poly.size(), polygon);
            ++polygon;
            s.next_line();
        } else {
            // comments, vt/vn/vp, g/o/s/usemtl/mtllib/l/p and any other statement
            s.next_line();
        }
    }
    finish_surface(m, name);
    return m;
}

}  // namespace detail
HEXGEN_NAMESPACE_END
