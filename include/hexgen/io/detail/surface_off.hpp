// hexgen/io/detail/surface_off.hpp
// OFF surface reader (Geomview Object File Format, ASCII).
//
// Header keyword [ST][C][N][4][n]OFF (OFF, COFF, NOFF, CNOFF, STOFF, 4OFF, nOFF with dimension 3 ...),
// optional when the file starts directly with the counts. '#' comments may appear anywhere, also before
// the keyword; the counts "nv nf [ne]" may follow on the same or a later line. Each vertex is read as
// x y z (x y z w for 4OFF, divided by w when w != 0) and the rest of its line (normal, colour, texture
// coordinate) is ignored; each face is "k i1 .. ik" followed by optional colour values, fan-triangulated.
// Counts are checked against the remaining bytes before anything is allocated. Binary OFF is rejected.
// Errors name the file and the line.
#pragma once
#include <string>
#include <string_view>
#include <vector>

#include "surface_common.hpp"
#include "text_scanner.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail {

inline SurfaceMesh parse_off(std::string_view bytes, std::string_view name) {
    if (bytes.empty()) fail_file(name, "empty file");
    TextScanner s(bytes, name);
    s.skip_space('#');
    if (s.eof()) s.fail("no OFF header (the file holds only comments or white space)");
    bool homogeneous = false;
    std::int64_t dim = 3;
    // the keyword is optional: a file may start with the counts (but "4OFF" starts with a digit too)
    std::size_t tok_len = 0;
    while (tok_len < s.remaining() && !TextScanner::is_space(s.position()[tok_len])) ++tok_len;
    const std::string_view first(s.position(), tok_len);
    const bool has_keyword = first.size() >= 3 && first.substr(first.size() - 3) == "OFF";
    const char c0 = s.peek();
    if (has_keyword || !((c0 >= '0' && c0 <= '9') || c0 == '+')) {
        const std::string_view kw = s.token();
        std::string_view k = kw;
        auto strip = [&](std::string_view pre) {
            if (k.substr(0, pre.size()) == pre) {
                k.remove_prefix(pre.size());
                return true;
            }
            return false;
        };
        strip("ST");
        strip("C");
        strip("N");
        homogeneous = strip("4");
        const bool ndim = strip("n");
        if (k != "OFF") s.fail("not an OFF file: the header keyword is '" + std::string(kw.substr(0, 24)) + "'");
        s.skip_blanks();
        if (s.peek() == 'B') s.fail("binary OFF is not supported");
        if (ndim) {
            dim = s.read_int("the nOFF dimension", true, '#');
            if (dim != 3) s.fail("nOFF with dimension " + std::to_string(dim) + " (only 3 is supported)");
        }
    }
    const std::int64_t nv = s.read_int("the vertex count", true, '#');
    const std::int64_t count_line = s.line();
    const std::int64_t nf = s.read_int("the face count", true, '#');
    // the edge count is optional and ignored: the next line may already be a vertex
    s.skip_blanks();
    if (s.peek() != '\n' && s.peek() != '#' && !s.eof()) (void)s.read_int("the edge count");
    s.next_line();
    if (nv < 0 || nf < 0) fail_at_line(name, count_line, "negative vertex or face count in the OFF header");
    if (nv > max_index_count || nf > max_index_count)
        fail_at_line(name, count_line, "vertex or face count too large for hexgen::Index");
    // every vertex takes at least 6 bytes ("0 0 0\n"), every face at least 8 ("3 0 1 2\n")
    const std::uint64_t min_bytes = 6 * std::uint64_t(nv) + 8 * std::uint64_t(nf);
    if (min_bytes > s.remaining() + 1)
        fail_at_line(name, count_line, "header declares " + std::to_string(nv) + " vertices and " + std::to_string(nf) +
               " faces, which cannot fit in the remaining " + std::to_string(s.remaining()) + " bytes");
    SurfaceMesh m;
    m.points.reserve(static_cast<std::size_t>(nv));
    m.triangles.reserve(static_cast<std::size_t>(nf));
    m.source_polygon.reserve(static_cast<std::size_t>(nf));
    for (std::int64_t i = 0; i < nv; ++i) {
        double x = s.read_double("vertex x", true, '#');
        double y = s.read_double("vertex y", true, '#');
        double z = s.read_double("vertex z", true, '#');
        if (homogeneous) {
            const double w = s.read_double("vertex w", true, '#');
            if (w != 0.0) {
                x /= w;
                y /= w;
                z /= w;
            }
        }
        if (!finite3(x, y, z)) s.fail("vertex coordinate is not finite (NaN or Inf)", i);
        m.points.emplace_back(x, y, z);
        s.next_line();
    }
    std::vector<Index> poly;
    for (std::int64_t f = 0; f < nf; ++f) {
        const std::int64_t k = s.read_int("the face vertex count", true, '#');
        if (k < 3) s.fail("face with " + std::to_string(k) + " vertices (at least 3 needed)", f);
        if (static_cast<std::uint64_t>(k) * 2 > s.remaining() + 1)
            s.fail("face declares " + std::to_string(k) + " vertices, more than the remaining bytes can hold", f);
        poly.clear();
        for (std::int64_t j = 0; j < k; ++j) {
            const std::int64_t v = s.read_int("a face vertex index", true, '#');
            if (v < 0 || v >= nv)
                s.fail("face vertex index " + std::to_string(v) + " is out of range (" + std::to_string(nv) +
                           " vertices, 0-based)",
                       f);
            poly.push_back(static_cast<Index>(v));
        }
        add_fan(m, poly.data(), poly.size(), static_cast<Index>(f));
        s.next_line();  // face colour
    }
    finish_surface(m, name);
    return m;
}

}  // namespace detail
HEXGEN_NAMESPACE_END
