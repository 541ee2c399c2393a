// hexgen/tree/rhombic_cell.hpp
// RhombicCell: the rhombic-dodecahedral (RD) tree cell policy, and the vertex-valence histogram of its roots.
//
// Input: a bounding box and RhombicCellOptions. Output (CellPolicy): rhombohedral roots from a tessellation of
// rhombic dodecahedra covering the box grown by margin * diagonal (default 5%).
// Lattice (DESIGN.md §2, world = origin + unit * lattice): RD centres are the points with all coordinates even
// and x+y+z = 0 (mod 4) (the FCC lattice); an RD centred at c has the 14 nodes c+(+-2,0,0), c+(0,+-2,0),
// c+(0,0,+-2), c+(+-1,+-1,+-1). Every RD whose interior meets the box is used. Adding the centre splits it
// into four rhombohedra: pick one of the two tetrahedral subsets T of the eight c+(+-1,+-1,+-1) nodes (T0: an
// even number of minus signs, T1: odd); for each far corner t in T the rhombohedron is c + a*e0 + b*e1 + c*e2
// (a,b,c in [0,1]) with e_i = t with sign i flipped (integer edges, volume 4, all edges sqrt(3)*unit, scaled
// Jacobian 4/3^1.5 = 0.7698 at every corner).
// Split choice: a node c+s, s in {+-1}^3, is a far corner (1 incident rhombohedron) of an RD whose T holds s
// and is incident to 3 rhombohedra otherwise; the 6 axis nodes always get 2 and the centre 4. With
// RdSplit::Optimized the choice per RD minimises sum over the (+-1,+-1,+-1)-type nodes of
// (valence - 2 * number of RDs at the node)^2 (8 for an interior node, the regular hex valence) by greedy
// sweeps in RD order (deterministic); RdSplit::OneDirection uses T0 everywhere (half of those nodes get
// valence 4, half 12). rd_valence_histogram() reports the resulting valences (paper, Table 1).
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <span>
#include <vector>

#include "../core/error.hpp"
#include "cell_policy.hpp"
#include "detail/morton.hpp"

HEXGEN_NAMESPACE_BEGIN

enum class RdSplit { OneDirection, Optimized };

struct RhombicCellOptions {
    double margin = 0.05;        ///< margin per side as a fraction of the box diagonal; default 0.05
    int target_roots = 256;      ///< wanted number of rhombohedral roots (approximate) when unit == 0; default 256
    double unit = 0.0;           ///< world length of one lattice unit (rhombohedron edge = sqrt(3)*unit); 0: from target_roots
    RdSplit split = RdSplit::Optimized;  ///< how each RD is split into 4 rhombohedra; default Optimized
    int sweeps = 16;             ///< most greedy sweeps of the split optimisation; default 16
};

class RhombicCell {
public:
    explicit RhombicCell(const Box& box, RhombicCellOptions options = {}) {
        if (box.empty()) throw Error("RhombicCell: empty bounding box");
        if (options.margin < 0) throw Error("RhombicCell: negative margin");
        if (options.unit < 0 || (options.unit == 0 && options.target_roots < 1))
            throw Error("RhombicCell: unit must be > 0 or target_roots >= 1");
        const double m = options.margin * std::max(box.diagonal(), 1e-300);
        const Point lo = box.lo - Point::Constant(m), hi = box.hi + Point::Constant(m);
        const Eigen::Vector3d ext = hi - lo;
        unit_ = options.unit;
        if (unit_ <= 0) {
            const double vol = std::max(ext.prod(), 1e-300);
            unit_ = std::cbrt(vol / (4.0 * options.target_roots));
            unit_ = std::max(unit_, ext.maxCoeff() / 4096.0);
        }
        origin_ = lo;  // lattice point 0 at the low corner of the grown box
        const Eigen::Vector3d bl = Eigen::Vector3d::Zero(), bh = ext / unit_;
        // RD centres 2z, z integer with even sum, whose RD interior meets [bl, bh]
        IVec3 zlo, zhi;
        for (int d = 0; d < 3; ++d) {
            zlo[d] = static_cast<std::int64_t>(std::floor((bl[d] - 2) / 2)) - 1;
            zhi[d] = static_cast<std::int64_t>(std::ceil((bh[d] + 2) / 2)) + 1;
        }
        if ((zhi[0] - zlo[0]) * (zhi[1] - zlo[1]) * (zhi[2] - zlo[2]) > 20'000'000)
            throw Error("RhombicCell: too many root cells (unit too small)");
        for (std::int64_t z = zlo[2]; z <= zhi[2]; ++z)
            for (std::int64_t y = zlo[1]; y <= zhi[1]; ++y)
                for (std::int64_t x = zlo[0]; x <= zhi[0]; ++x) {
                    if (((x + y + z) & 1) != 0) continue;
                    const IVec3 c{2 * x, 2 * y, 2 * z};
                    double dist[3];
                    for (int d = 0; d < 3; ++d)
                        dist[d] = std::max({0.0, bl[d] - double(c[d]), double(c[d]) - bh[d]});
                    const double worst = std::max({dist[0] + dist[1], dist[0] + dist[2], dist[1] + dist[2]});
                    if (worst >= 2.0) continue;
                    centres_.push_back(c);
                }
        // centre -> RD index
        centre_index_ = detail::KeyIndex(centres_.size() + 16);
        for (std::size_t i = 0; i < centres_.size(); ++i) {
            bool ins;
            centre_index_.find_or_insert(centres_[i], static_cast<std::int32_t>(i), ins);
        }
        choice_.assign(centres_.size(), 0);
        if (options.split == RdSplit::Optimized) optimise_splits(options.sweeps);
        build_roots();
    }

    std::span<const RootCell> roots() const { return roots_; }
    Point origin() const { return origin_; }
    double unit() const { return unit_; }
    /// Number of rhombic dodecahedra (roots / 4).
    std::size_t num_dodecahedra() const { return centres_.size(); }
    /// Lattice centre of RD i and its split (0: T0 even, 1: T1 odd). Roots 4i..4i+3 belong to RD i.
    IVec3 centre(std::size_t i) const { return centres_[i]; }
    int split(std::size_t i) const { return choice_[i]; }

    std::int32_t locate_root(const Point& x) const {
        const Eigen::Vector3d y = (x - origin_) / unit_;
        // nearest point of D3 to y/2 (Conway & Sloane): round, fix the parity on the worst coordinate
        const Eigen::Vector3d h = 0.5 * y;
        IVec3 f;
        int worst = 0;
        double wd = -1;
        for (int d = 0; d < 3; ++d) {
            f[d] = static_cast<std::int64_t>(std::llround(h[d]));
            const double e = std::abs(h[d] - double(f[d]));
            if (e > wd) {
                wd = e;
                worst = d;
            }
        }
        if (((f[0] + f[1] + f[2]) & 1) != 0) f[worst] += (h[worst] > double(f[worst])) ? 1 : -1;
        const IVec3 c{2 * f[0], 2 * f[1], 2 * f[2]};
        const std::int32_t rd = centre_index_.find(c);
        if (rd < 0) return -1;
        std::int32_t best = -1;
        double best_min = -1e300;
        for (int q = 0; q < 4; ++q) {
            const std::int32_t r = 4 * rd + q;
            const Eigen::Vector3d l = inverse_[r] * (y - Eigen::Vector3d(double(roots_[r].corner[0]), double(roots_[r].corner[1]),
                                                                        double(roots_[r].corner[2])));
            const double mn = std::min({l[0], l[1], l[2], 1 - l[0], 1 - l[1], 1 - l[2]});
            if (mn > best_min) {
                best_min = mn;
                best = r;
            }
        }
        return best_min >= -1e-9 ? best : -1;
    }

    /// The 4 rhombohedra of an RD centred at lattice point c with split s (0: T0, 1: T1), right-handed.
    static std::array<RootCell, 4> split_cells(const IVec3& c, int s) {
        std::array<RootCell, 4> out;
        int n = 0;
        for (int q = 0; q < 8; ++q) {
            const IVec3 t{(q & 1) ? -1 : 1, (q & 2) ? -1 : 1, (q & 4) ? -1 : 1};
            const int minus = (t[0] < 0) + (t[1] < 0) + (t[2] < 0);
            if ((minus & 1) != s) continue;
            RootCell rc;
            rc.corner = c;
            for (int i = 0; i < 3; ++i) {
                rc.axes[i] = t;
                rc.axes[i][i] = -t[i];
            }
            const auto& a = rc.axes;
            const std::int64_t det = a[0][0] * (a[1][1] * a[2][2] - a[2][1] * a[1][2]) -
                                     a[1][0] * (a[0][1] * a[2][2] - a[2][1] * a[0][2]) +
                                     a[2][0] * (a[0][1] * a[1][2] - a[1][1] * a[0][2]);
            if (det < 0) std::swap(rc.axes[1], rc.axes[2]);
            out[n++] = rc;
        }
        return out;
    }

private:
    void optimise_splits(int sweeps) {
        // node c+s of RD i, s in {+-1}^3; contribution 1 if parity(s) == choice (far corner) else 3
        const std::size_t n = centres_.size();
        detail::KeyIndex nodes(8 * n + 16);
        std::vector<std::array<std::int32_t, 8>> node_of(n);
        std::vector<int> count;  // RDs at node
        for (std::size_t i = 0; i < n; ++i)
            for (int q = 0; q < 8; ++q) {
                const IVec3 s{(q & 1) ? -1 : 1, (q & 2) ? -1 : 1, (q & 4) ? -1 : 1};
                const IVec3 v{centres_[i][0] + s[0], centres_[i][1] + s[1], centres_[i][2] + s[2]};
                bool ins = false;
                const std::int32_t id = nodes.find_or_insert(v, static_cast<std::int32_t>(count.size()), ins);
                if (ins) count.push_back(0);
                ++count[id];
                node_of[i][q] = id;
            }
        auto parity = [](int q) { return (((q & 1) != 0) + ((q & 2) != 0) + ((q & 4) != 0)) & 1; };
        std::vector<int> val(count.size(), 0);
        for (std::size_t i = 0; i < n; ++i)
            for (int q = 0; q < 8; ++q) val[node_of[i][q]] += (parity(q) == choice_[i]) ? 1 : 3;
        auto cost = [&](std::int32_t v, int value) {
            const int d = value - 2 * count[v];
            return d * d;
        };
        for (int sweep = 0; sweep < sweeps; ++sweep) {
            bool changed = false;
            for (std::size_t i = 0; i < n; ++i) {
                int delta = 0;
                for (int q = 0; q < 8; ++q) {
                    const std::int32_t v = node_of[i][q];
                    const int now = (parity(q) == choice_[i]) ? 1 : 3;
                    const int after = 4 - now;
                    delta += cost(v, val[v] - now + after) - cost(v, val[v]);
                }
                if (delta < 0) {
                    for (int q = 0; q < 8; ++q) {
                        const std::int32_t v = node_of[i][q];
                        const int now = (parity(q) == choice_[i]) ? 1 : 3;
                        val[v] += 4 - 2 * now;
                    }
                    choice_[i] = 1 - choice_[i];
                    changed = true;
                }
            }
            if (!changed) break;
        }
    }

    void build_roots() {
        roots_.clear();
        inverse_.clear();
        roots_.reserve(4 * centres_.size());
        for (std::size_t i = 0; i < centres_.size(); ++i)
            for (const RootCell& rc : split_cells(centres_[i], choice_[i])) {
                roots_.push_back(rc);
                Eigen::Matrix3d A;
                for (int a = 0; a < 3; ++a)
                    for (int b = 0; b < 3; ++b) A(a, b) = double(rc.axes[b][a]);
                inverse_.push_back(A.inverse());
            }
    }

    std::vector<IVec3> centres_;
    std::vector<int> choice_;
    std::vector<RootCell> roots_;
    std::vector<Eigen::Matrix3d> inverse_;
    detail::KeyIndex centre_index_{16};
    Point origin_ = Point::Zero();
    double unit_ = 1.0;
};

/// Histogram of vertex valences (number of incident hexes) of a root tessellation.
struct ValenceHistogram {
    std::vector<std::int64_t> all;       ///< all[v] = number of vertices with valence v
    std::vector<std::int64_t> interior;  ///< the same for vertices on no boundary face
    /// Interior vertices whose valence is not 8 (irregular).
    std::int64_t interior_irregular() const {
        std::int64_t n = 0;
        for (std::size_t v = 0; v < interior.size(); ++v)
            if (v != 8) n += interior[v];
        return n;
    }
};

/// Valence histogram of the hex mesh formed by the root cells of a policy (paper, Table 1, for RhombicCell).
template <class Policy>
ValenceHistogram root_valence_histogram(const Policy& policy) {
    const auto roots = policy.roots();
    detail::KeyIndex index(8 * roots.size() + 16);
    std::vector<int> valence;
    std::vector<std::array<std::int32_t, 8>> hexes(roots.size());
    for (std::size_t r = 0; r < roots.size(); ++r)
        for (int q = 0; q < 8; ++q) {
            static constexpr int cc[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
            IVec3 g;
            for (int d = 0; d < 3; ++d)
                g[d] = roots[r].corner[d] + roots[r].axes[0][d] * cc[q][0] + roots[r].axes[1][d] * cc[q][1] +
                       roots[r].axes[2][d] * cc[q][2];
            bool ins = false;
            const std::int32_t v = index.find_or_insert(g, static_cast<std::int32_t>(valence.size()), ins);
            if (ins) valence.push_back(0);
            ++valence[v];
            hexes[r][q] = v;
        }
    // boundary faces: faces (as sorted vertex quadruples) used once
    static constexpr int faces[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
    std::vector<std::array<std::int32_t, 4>> fl;
    fl.reserve(6 * roots.size());
    for (const auto& h : hexes)
        for (const auto& f : faces) {
            std::array<std::int32_t, 4> k{h[f[0]], h[f[1]], h[f[2]], h[f[3]]};
            std::sort(k.begin(), k.end());
            fl.push_back(k);
        }
    std::sort(fl.begin(), fl.end());
    std::vector<std::uint8_t> boundary(valence.size(), 0);
    for (std::size_t i = 0; i < fl.size();) {
        std::size_t j = i;
        while (j < fl.size() && fl[j] == fl[i]) ++j;
        if (j - i == 1)
            for (std::int32_t v : fl[i]) boundary[v] = 1;
        i = j;
    }
    ValenceHistogram h;
    for (std::size_t v = 0; v < valence.size(); ++v) {
        const auto val = static_cast<std::size_t>(valence[v]);
        if (h.all.size() <= val) h.all.resize(val + 1, 0);
        ++h.all[val];
        if (!boundary[v]) {
            if (h.interior.size() <= val) h.interior.resize(val + 1, 0);
            ++h.interior[val];
        }
    }
    return h;
}

/// Valence histogram of the rhombohedral root tessellation of a RhombicCell.
inline ValenceHistogram rd_valence_histogram(const RhombicCell& cell) { return root_valence_histogram(cell); }

HEXGEN_NAMESPACE_END
