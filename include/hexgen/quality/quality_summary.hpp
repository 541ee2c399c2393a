// hexgen/quality/quality_summary.hpp
// Quality statistics of a whole hex mesh: scaled Jacobian (Verdict) distribution and edge ratio.
//
//   scaled_jacobians(mesh, threads)   per-hex scaled Jacobian, hex order (0 for a degenerate hex)
//   summarize_quality(mesh, threads)  QualitySummary: count, min / max / mean, percentiles p1 p5 p50,
//                                     a fixed 20-bin histogram over [-1, 1], counts below 0, 0.2 and 0.5,
//                                     degenerate count, worst hex, and edge ratio min / mean / max
//   to_json(summary)                  one JSON object (keys as the field names)
//   to_text(summary)                  a human report with an ASCII histogram
//
// Degenerate hexes (a zero-length edge or principal axis, see scaled_jacobian.hpp) are counted in
// `degenerate` and left out of every other statistic (they are never folded in as 0 or as Verdict's 1e30).
// Results are identical for any thread count: the per-hex values are computed independently and every
// reduction runs over fixed-size chunks combined in order.
#pragma once
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "../core/hex_mesh.hpp"
#include "../core/parallel.hpp"
#include "hex_metrics.hpp"
#include "scaled_jacobian.hpp"

HEXGEN_NAMESPACE_BEGIN

struct QualitySummary {
    /// Histogram bins: bin i counts scaled Jacobians in [-1 + i*0.1, -1 + (i+1)*0.1); the last bin also
    /// holds exactly 1.0 (the value of a cube). Bin 10 starts at 0.
    static constexpr int histogram_bins = 20;
    static constexpr double histogram_lo = -1.0;
    static constexpr double histogram_width = 0.1;

    std::size_t count = 0;       ///< number of hexes in the mesh
    std::size_t evaluated = 0;   ///< non-degenerate hexes (the ones the statistics below describe)
    std::size_t degenerate = 0;  ///< hexes with a zero-length edge or principal axis, or a repeated corner

    // scaled Jacobian over the non-degenerate hexes (NaN when evaluated == 0)
    double min = std::numeric_limits<double>::quiet_NaN();   ///< lowest scaled Jacobian
    double max = std::numeric_limits<double>::quiet_NaN();   ///< highest scaled Jacobian
    double mean = std::numeric_limits<double>::quiet_NaN();  ///< arithmetic mean
    double p1 = std::numeric_limits<double>::quiet_NaN();    ///< 1st percentile (linear between ranks)
    double p5 = std::numeric_limits<double>::quiet_NaN();    ///< 5th percentile
    double p50 = std::numeric_limits<double>::quiet_NaN();   ///< median
    std::array<std::size_t, histogram_bins> histogram{};     ///< see histogram_bins
    std::size_t below_0 = 0;    ///< scaled Jacobian < 0 (inverted)
    std::size_t below_0_2 = 0;  ///< scaled Jacobian < 0.2
    std::size_t below_0_5 = 0;  ///< scaled Jacobian < 0.5
    /// The worst hex: the first degenerate hex if there is one, else the one with the lowest scaled
    /// Jacobian (lowest index on ties); invalid_index for an empty mesh.
    Index worst_hex = invalid_index;

    // edge ratio (longest / shortest edge) over the non-degenerate hexes
    double edge_ratio_min = std::numeric_limits<double>::quiet_NaN();
    double edge_ratio_mean = std::numeric_limits<double>::quiet_NaN();
    double edge_ratio_max = std::numeric_limits<double>::quiet_NaN();
    Index worst_edge_ratio_hex = invalid_index;  ///< non-degenerate hex with the largest edge ratio

    /// Lower bound of histogram bin i.
    static constexpr double bin_lo(int i) { return histogram_lo + i * histogram_width; }
};

namespace detail {
/// Shortest round-trip decimal form of x, "null" for NaN / infinity (JSON has neither). Locale free.
inline std::string json_number(double x) {
    if (!std::isfinite(x)) return "null";
    char buf[64];
    auto r = std::to_chars(buf, buf + sizeof buf, x);
    return std::string(buf, r.ptr);
}
/// Fixed-point with `digits` decimals, locale free (for the text reports).
inline std::string fixed_number(double x, int digits) {
    if (std::isnan(x)) return "n/a";
    if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
    char buf[64];
    auto r = std::to_chars(buf, buf + sizeof buf, x, std::chars_format::fixed, digits);
    return std::string(buf, r.ptr);
}
/// General (%g-like) with `digits` significant digits, locale free.
inline std::string general_number(double x, int digits = 6) {
    if (std::isnan(x)) return "n/a";
    if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
    char buf[64];
    auto r = std::to_chars(buf, buf + sizeof buf, x, std::chars_format::general, digits);
    return std::string(buf, r.ptr);
}
/// JSON string literal with escapes.
inline std::string json_string(const std::string& s) {
    std::string o = "\"";
    for (unsigned char c : s) {
        switch (c) {
            case '"': o += "\\\""; break;
            case '\\': o += "\\\\"; break;
            case '\n': o += "\\n"; break;
            case '\r': o += "\\r"; break;
            case '\t': o += "\\t"; break;
            default:
                if (c < 0x20) {
                    const char* hex = "0123456789abcdef";
                    o += "\\u00";
                    o += hex[c >> 4];
                    o += hex[c & 15];
                } else {
                    o += static_cast<char>(c);
                }
        }
    }
    return o + "\"";
}
/// True when two corners of the hex share a point index.
inline bool has_repeated_corner(const Hex& h) {
    for (int i = 0; i < 8; ++i)
        for (int j = i + 1; j < 8; ++j)
            if (h[i] == h[j]) return true;
    return false;
}
/// Percentile p in [0,100] of sorted values, linear between the closest ranks (numpy's default).
inline double percentile_sorted(const std::vector<double>& s, double p) {
    if (s.empty()) return std::numeric_limits<double>::quiet_NaN();
    const double r = p / 100.0 * static_cast<double>(s.size() - 1);
    const std::size_t i = static_cast<std::size_t>(std::floor(r));
    if (i + 1 >= s.size()) return s.back();
    const double t = r - static_cast<double>(i);
    return s[i] + t * (s[i + 1] - s[i]);
}
inline constexpr std::size_t reduction_chunk = 4096;
}  // namespace detail

/// Scaled Jacobian of every hex (hex order); 0 for a degenerate hex (see hex_jacobian to tell them apart).
inline std::vector<double> scaled_jacobians(const HexMesh& mesh, int threads = 0) {
    std::vector<double> r(mesh.hexes.size());
    parallel_for(mesh.hexes.size(), threads,
                 [&](std::size_t h) { r[h] = hex_jacobian(mesh.corners(static_cast<Index>(h))).scaled_jacobian; });
    return r;
}

/// Scaled Jacobian and edge ratio statistics of a mesh (see QualitySummary). Corner indices must be valid
/// point indices.
inline QualitySummary summarize_quality(const HexMesh& mesh, int threads = 0) {
    QualitySummary s;
    const std::size_t n = mesh.hexes.size();
    s.count = n;
    if (n == 0) return s;
    std::vector<double> sj(n), er(n);
    std::vector<std::uint8_t> degen(n);
    parallel_for(n, threads, [&](std::size_t h) {
        const auto c = mesh.corners(static_cast<Index>(h));
        const HexJacobian j = hex_jacobian(c);
        const bool d = j.degenerate || detail::has_repeated_corner(mesh.hexes[h]) || !std::isfinite(j.scaled_jacobian);
        degen[h] = d ? 1 : 0;
        sj[h] = j.scaled_jacobian;
        er[h] = hex_edge_ratio(c);
    });

    // fixed-size chunks, each reduced alone, combined in chunk order: same result on any thread count
    struct Partial {
        std::size_t evaluated = 0, degenerate = 0, b0 = 0, b02 = 0, b05 = 0;
        double sum = 0.0, er_sum = 0.0;
        double min = std::numeric_limits<double>::infinity(), max = -std::numeric_limits<double>::infinity();
        double er_min = std::numeric_limits<double>::infinity(), er_max = -std::numeric_limits<double>::infinity();
        Index worst = invalid_index, first_degenerate = invalid_index, worst_er = invalid_index;
        std::array<std::size_t, QualitySummary::histogram_bins> hist{};
    };
    const std::size_t chunks = (n + detail::reduction_chunk - 1) / detail::reduction_chunk;
    std::vector<Partial> parts(chunks);
    parallel_for(chunks, threads, [&](std::size_t c) {
        Partial& p = parts[c];
        const std::size_t lo = c * detail::reduction_chunk, hi = std::min(n, lo + detail::reduction_chunk);
        for (std::size_t h = lo; h < hi; ++h) {
            if (degen[h]) {
                ++p.degenerate;
                if (p.first_degenerate == invalid_index) p.first_degenerate = static_cast<Index>(h);
                continue;
            }
            const double v = sj[h];
            ++p.evaluated;
            p.sum += v;
            if (v < p.min) {
                p.min = v;
                p.worst = static_cast<Index>(h);
            }
            p.max = std::max(p.max, v);
            if (v < 0.0) ++p.b0;
            if (v < 0.2) ++p.b02;
            if (v < 0.5) ++p.b05;
            int bin = static_cast<int>(std::floor((v - QualitySummary::histogram_lo) * (1.0 / QualitySummary::histogram_width)));
            bin = std::clamp(bin, 0, QualitySummary::histogram_bins - 1);
            ++p.hist[bin];
            const double e = er[h];
            p.er_sum += e;
            p.er_min = std::min(p.er_min, e);
            if (e > p.er_max) {
                p.er_max = e;
                p.worst_er = static_cast<Index>(h);
            }
        }
    }, 1);

    Partial t;
    for (const Partial& p : parts) {
        t.evaluated += p.evaluated;
        t.degenerate += p.degenerate;
        t.b0 += p.b0;
        t.b02 += p.b02;
        t.b05 += p.b05;
        t.sum += p.sum;
        t.er_sum += p.er_sum;
        if (p.min < t.min) {
            t.min = p.min;
            t.worst = p.worst;
        }
        t.max = std::max(t.max, p.max);
        t.er_min = std::min(t.er_min, p.er_min);
        if (p.er_max > t.er_max) {
            t.er_max = p.er_max;
            t.worst_er = p.worst_er;
        }
        if (t.first_degenerate == invalid_index) t.first_degenerate = p.first_degenerate;
        for (int b = 0; b < QualitySummary::histogram_bins; ++b) t.hist[b] += p.hist[b];
    }
    s.evaluated = t.evaluated;
    s.degenerate = t.degenerate;
    s.below_0 = t.b0;
    s.below_0_2 = t.b02;
    s.below_0_5 = t.b05;
    s.histogram = t.hist;
    s.worst_hex = t.first_degenerate != invalid_index ? t.first_degenerate : t.worst;
    if (t.evaluated > 0) {
        s.min = t.min;
        s.max = t.max;
        s.mean = t.sum / static_cast<double>(t.evaluated);
        s.edge_ratio_min = t.er_min;
        s.edge_ratio_max = t.er_max;
        s.edge_ratio_mean = t.er_sum / static_cast<double>(t.evaluated);
        s.worst_edge_ratio_hex = t.worst_er;
        std::vector<double> vals;
        vals.reserve(t.evaluated);
        for (std::size_t h = 0; h < n; ++h)
            if (!degen[h]) vals.push_back(sj[h]);
        std::sort(vals.begin(), vals.end());
        s.p1 = detail::percentile_sorted(vals, 1.0);
        s.p5 = detail::percentile_sorted(vals, 5.0);
        s.p50 = detail::percentile_sorted(vals, 50.0);
    }
    return s;
}

/// The summary as one JSON object; NaN (no evaluated hex) is written as null. The histogram is an
/// object {"lo": -1, "width": 0.1, "counts": [...]}.
inline std::string to_json(const QualitySummary& s) {
    using detail::json_number;
    std::string o = "{";
    o += "\"count\":" + std::to_string(s.count);
    o += ",\"evaluated\":" + std::to_string(s.evaluated);
    o += ",\"degenerate\":" + std::to_string(s.degenerate);
    o += ",\"scaled_jacobian\":{\"min\":" + json_number(s.min) + ",\"max\":" + json_number(s.max) +
         ",\"mean\":" + json_number(s.mean) + ",\"p1\":" + json_number(s.p1) + ",\"p5\":" + json_number(s.p5) +
         ",\"p50\":" + json_number(s.p50) + ",\"below_0\":" + std::to_string(s.below_0) +
         ",\"below_0_2\":" + std::to_string(s.below_0_2) + ",\"below_0_5\":" + std::to_string(s.below_0_5) +
         ",\"worst_hex\":" + std::to_string(s.worst_hex) + ",\"histogram\":{\"lo\":" +
         json_number(QualitySummary::histogram_lo) + ",\"width\":" + json_number(QualitySummary::histogram_width) +
         ",\"counts\":[";
    for (int b = 0; b < QualitySummary::histogram_bins; ++b) {
        if (b) o += ',';
        o += std::to_string(s.histogram[b]);
    }
    o += "]}}";
    o += ",\"edge_ratio\":{\"min\":" + json_number(s.edge_ratio_min) + ",\"mean\":" + json_number(s.edge_ratio_mean) +
         ",\"max\":" + json_number(s.edge_ratio_max) + ",\"worst_hex\":" + std::to_string(s.worst_edge_ratio_hex) + "}";
    o += "}";
    return o;
}

/// A human report: statistics, then one histogram line per bin with a bar scaled to the fullest bin.
inline std::string to_text(const QualitySummary& s) {
    using detail::fixed_number;
    std::string o;
    o += "hexes: " + std::to_string(s.count) + " (degenerate " + std::to_string(s.degenerate) + ")\n";
    o += "scaled Jacobian: min " + fixed_number(s.min, 4) + "  mean " + fixed_number(s.mean, 4) + "  max " +
         fixed_number(s.max, 4) + "\n";
    o += "  percentiles: p1 " + fixed_number(s.p1, 4) + "  p5 " + fixed_number(s.p5, 4) + "  p50 " +
         fixed_number(s.p50, 4) + "\n";
    o += "  below 0: " + std::to_string(s.below_0) + "  below 0.2: " + std::to_string(s.below_0_2) +
         "  below 0.5: " + std::to_string(s.below_0_5) + "  worst hex: " +
         (s.worst_hex == invalid_index ? std::string("none") : std::to_string(s.worst_hex)) + "\n";
    o += "edge ratio: min " + fixed_number(s.edge_ratio_min, 3) + "  mean " + fixed_number(s.edge_ratio_mean, 3) +
         "  max " + fixed_number(s.edge_ratio_max, 3) + "\n";
    std::size_t top = 0;
    for (std::size_t c : s.histogram) top = std::max(top, c);
    if (s.evaluated == 0) return o;
    o += "histogram of the scaled Jacobian:\n";
    constexpr int bar = 50;
    for (int b = 0; b < QualitySummary::histogram_bins; ++b) {
        const double lo = QualitySummary::bin_lo(b), hi = QualitySummary::bin_lo(b + 1);
        std::string lo_s = fixed_number(lo + 0.0, 1), hi_s = fixed_number(hi + 0.0, 1);
        if (lo_s == "-0.0") lo_s = "0.0";
        if (hi_s == "-0.0") hi_s = "0.0";
        std::string line = "  [" + std::string(lo_s.size() < 4 ? 4 - lo_s.size() : 0, ' ') + lo_s + "," +
                           std::string(hi_s.size() < 4 ? 4 - hi_s.size() : 0, ' ') + hi_s +
                           (b + 1 == QualitySummary::histogram_bins ? "] " : ") ");
        std::string cnt = std::to_string(s.histogram[b]);
        line += std::string(cnt.size() < 10 ? 10 - cnt.size() : 0, ' ') + cnt + " ";
        const int len = top ? static_cast<int>((s.histogram[b] * bar + top - 1) / top) : 0;
        line += std::string(static_cast<std::size_t>(len), '#');
        o += line + "\n";
    }
    return o;
}

HEXGEN_NAMESPACE_END
