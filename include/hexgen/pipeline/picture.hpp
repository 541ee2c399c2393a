// hexgen/pipeline/picture.hpp
// An SVG picture of a hex mesh: a planar cross-section with every cut hex coloured by its scaled
// Jacobian, and the scaled-Jacobian histogram beside it.
//
//   std::string picture_svg(const HexMesh&, const PictureOptions& = {})   the SVG document
//   void write_picture(const HexMesh&, path, const PictureOptions& = {})  written atomically (a temporary
//                                                                          file in the same folder, renamed)
// The section plane is axis = value (axis 0/1/2 = x/y/z; value NaN = the middle of the bounding box).
// Each hex is cut by the plane: the polygon joins the points where its 12 edges cross the plane, ordered by
// angle around their mean (exact for convex hexes). Colours: red (SJ <= 0) -> orange -> yellow (0.5) ->
// green (1). The histogram has the 20 bins of QualitySummary over [-1, 1] with log-scaled bar heights.
#pragma once
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "../core/error.hpp"
#include "../core/hex_mesh.hpp"
#include "../quality/quality_summary.hpp"

HEXGEN_NAMESPACE_BEGIN

struct PictureOptions {
    int axis = 2;  ///< normal of the section plane: 0 = x, 1 = y, 2 = z. Default z.
    double value = std::numeric_limits<double>::quiet_NaN();  ///< plane position; NaN = bounding-box middle
    int width = 900;        ///< width of the section panel in pixels (the histogram adds 340)
    std::string title;      ///< text above the picture (empty: a default with the hex count)
    int threads = 0;        ///< threads for the scaled Jacobians (<= 0: all hardware threads)
};

namespace detail {
inline std::string sj_colour(double sj) {
    double t = std::clamp(sj, 0.0, 1.0);
    int r, g, b;
    if (sj <= 0) {
        r = 200, g = 0, b = 0;
    } else if (t < 0.5) {
        r = 255, g = static_cast<int>(60 + 380 * t), b = 40;
    } else {
        r = static_cast<int>(255 - 400 * (t - 0.5)), g = 230 - static_cast<int>(60 * (t - 0.5)), b = 60;
    }
    char buf[16];
    std::snprintf(buf, sizeof buf, "#%02x%02x%02x", std::clamp(r, 0, 255), std::clamp(g, 0, 255), std::clamp(b, 0, 255));
    return buf;
}
}  // namespace detail

inline std::string picture_svg(const HexMesh& mesh, const PictureOptions& opt = {}) {
    if (opt.axis < 0 || opt.axis > 2) throw Error("picture: axis must be 0, 1 or 2 (x, y, z)");
    const Box box = mesh.bounding_box();
    const int ax = opt.axis, u = (ax + 1) % 3, v = (ax + 2) % 3;
    const double plane = std::isnan(opt.value) ? (box.empty() ? 0.0 : box.center()[ax]) : opt.value;
    const std::vector<double> sj = scaled_jacobians(mesh, opt.threads);
    const QualitySummary qs = summarize_quality(mesh, opt.threads);

    struct Poly {
        std::vector<std::array<double, 2>> p;
        double sj;
    };
    std::vector<Poly> polys;
    for (Index h = 0; h < mesh.num_hexes(); ++h) {
        const auto P = mesh.corners(h);
        double lo = P[0][ax], hi = P[0][ax];
        for (const auto& q : P) lo = std::min(lo, q[ax]), hi = std::max(hi, q[ax]);
        if (!(lo < plane && plane < hi)) continue;
        Poly poly{{}, sj[h]};
        for (const auto& e : hex_topology::edges) {
            const double a = P[e[0]][ax] - plane, b = P[e[1]][ax] - plane;
            if ((a < 0) == (b < 0)) continue;
            const double t = a / (a - b);
            const Point x = P[e[0]] + t * (P[e[1]] - P[e[0]]);
            poly.p.push_back({x[u], x[v]});
        }
        if (poly.p.size() < 3) continue;
        double cx = 0, cy = 0;
        for (auto& q : poly.p) cx += q[0], cy += q[1];
        cx /= poly.p.size(), cy /= poly.p.size();
        std::sort(poly.p.begin(), poly.p.end(), [&](const auto& a, const auto& b) {
            return std::atan2(a[1] - cy, a[0] - cx) < std::atan2(b[1] - cy, b[0] - cx);
        });
        polys.push_back(std::move(poly));
    }

    const double W = std::max(200, opt.width), margin = 20, top = 40;
    const double du = box.empty() ? 1 : std::max(1e-300, box.hi[u] - box.lo[u]);
    const double dv = box.empty() ? 1 : std::max(1e-300, box.hi[v] - box.lo[v]);
    const double scale = (W - 2 * margin) / std::max(du, dv);
    const double H = std::max(2 * margin + dv * scale + top, 380.0);
    const double hist_w = 340, total_w = W + hist_w;
    const char* names = "xyz";
    std::ostringstream s;
    s.imbue(std::locale::classic());
    s.precision(6);
    s << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << total_w << "\" height=\"" << H << "\" viewBox=\"0 0 "
      << total_w << ' ' << H << "\">\n"
      << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
    std::string title = opt.title.empty() ? "hexgen: " + std::to_string(mesh.num_hexes()) + " hexes" : opt.title;
    for (char& c : title)
        if (c == '<' || c == '>' || c == '&') c = ' ';
    s << "<text x=\"" << margin << "\" y=\"24\" font-family=\"sans-serif\" font-size=\"16\">" << title << " — section "
      << names[ax] << " = " << plane << ", " << polys.size() << " cut hexes, coloured by scaled Jacobian</text>\n";
    s << "<g stroke=\"#333\" stroke-width=\"" << std::clamp(0.5 * std::sqrt(2000.0 / std::max<std::size_t>(1, polys.size())), 0.1, 1.0)
      << "\" stroke-linejoin=\"round\">\n";
    for (const Poly& p : polys) {
        s << "<polygon fill=\"" << detail::sj_colour(p.sj) << "\" points=\"";
        for (const auto& q : p.p)
            s << (margin + (q[0] - box.lo[u]) * scale) << ',' << (top + margin + (box.hi[v] - q[1]) * scale) << ' ';
        s << "\"/>\n";
    }
    s << "</g>\n";
    // histogram panel
    const double hx = W + 20, hy = top + 20, hw = hist_w - 50, hh = 240;
    std::size_t maxc = 1;
    for (auto c : qs.histogram) maxc = std::max(maxc, c);
    s << "<g font-family=\"sans-serif\" font-size=\"11\">\n";
    s << "<text x=\"" << hx << "\" y=\"" << hy - 6 << "\" font-size=\"13\">scaled Jacobian histogram (log scale)</text>\n";
    s << "<rect x=\"" << hx << "\" y=\"" << hy << "\" width=\"" << hw << "\" height=\"" << hh
      << "\" fill=\"none\" stroke=\"#888\"/>\n";
    const double bw = hw / QualitySummary::histogram_bins;
    for (int i = 0; i < QualitySummary::histogram_bins; ++i) {
        const std::size_t c = qs.histogram[i];
        if (!c) continue;
        const double frac = std::log1p(double(c)) / std::log1p(double(maxc));
        const double lo_sj = QualitySummary::histogram_lo + i * QualitySummary::histogram_width;
        s << "<rect x=\"" << hx + i * bw + 1 << "\" y=\"" << hy + hh * (1 - frac) << "\" width=\"" << bw - 2
          << "\" height=\"" << hh * frac << "\" fill=\"" << detail::sj_colour(lo_sj + 0.05) << "\" stroke=\"#333\" stroke-width=\"0.5\"><title>["
          << lo_sj << ", " << lo_sj + QualitySummary::histogram_width << "): " << c << "</title></rect>\n";
    }
    for (int k = 0; k <= 4; ++k) {
        const double val = -1 + 0.5 * k;
        s << "<text x=\"" << hx + hw * k / 4.0 - 8 << "\" y=\"" << hy + hh + 14 << "\">" << val << "</text>\n";
    }
    auto line = [&](int row, const std::string& text) {
        s << "<text x=\"" << hx << "\" y=\"" << hy + hh + 36 + 16 * row << "\">" << text << "</text>\n";
    };
    auto num = [](double x) {
        std::ostringstream o;
        o.imbue(std::locale::classic());
        o.precision(4);
        o << x;
        return o.str();
    };
    line(0, "hexes: " + std::to_string(qs.count) + "   degenerate: " + std::to_string(qs.degenerate));
    line(1, "min SJ: " + num(qs.min) + "   mean SJ: " + num(qs.mean));
    line(2, "SJ < 0: " + std::to_string(qs.below_0) + "   < 0.2: " + std::to_string(qs.below_0_2) +
                "   < 0.5: " + std::to_string(qs.below_0_5));
    s << "</g>\n</svg>\n";
    return s.str();
}

/// Writes picture_svg(mesh, options) to path atomically; throws hexgen::Error on failure (the target is
/// then untouched).
inline void write_picture(const HexMesh& mesh, const std::filesystem::path& path, const PictureOptions& opt = {}) {
    const std::string svg = picture_svg(mesh, opt);
    std::filesystem::path tmp = path;
    tmp += ".tmp";
    {
        std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
        if (!f) throw Error("cannot write picture", {path.string()});
        f.write(svg.data(), static_cast<std::streamsize>(svg.size()));
        f.close();
        if (!f) {
            std::error_code ec;
            std::filesystem::remove(tmp, ec);
            throw Error("cannot write picture", {path.string()});
        }
    }
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec) {
        std::filesystem::remove(tmp, ec);
        throw Error("cannot write picture: " + ec.message(), {path.string()});
    }
}

HEXGEN_NAMESPACE_END
