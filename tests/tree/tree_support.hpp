// Helpers for the tree tests: analytic distance fields, policy factories, brute-force geometric checks that do
// not use the tree's own neighbour code.
#pragma once
#include <hexgen/tree/criteria.hpp>
#include <hexgen/tree/cube_cell.hpp>
#include <hexgen/tree/rhombic_cell.hpp>
#include <hexgen/tree/tree.hpp>

#include <random>
#include <vector>

namespace hexgen_test {

/// Signed distance to a sphere.
struct SphereField {
    hexgen::Point c = hexgen::Point::Zero();
    double r = 1.0;
    double signed_distance(const hexgen::Point& p) const { return (p - c).norm() - r; }
    double signed_distance(const hexgen::Point& p, Eigen::Vector3d& g) const {
        const Eigen::Vector3d d = p - c;
        const double n = d.norm();
        g = n > 0 ? Eigen::Vector3d(d / n) : Eigen::Vector3d(1, 0, 0);
        return n - r;
    }
};

/// Signed distance to a torus around z (major R, minor r).
struct TorusField {
    double R = 1.0, r = 0.3;
    double signed_distance(const hexgen::Point& p) const {
        const double q = std::hypot(p.x(), p.y()) - R;
        return std::hypot(q, p.z()) - r;
    }
    double signed_distance(const hexgen::Point& p, Eigen::Vector3d& g) const {
        const double rho = std::hypot(p.x(), p.y());
        const double q = rho - R;
        const double n = std::hypot(q, p.z());
        if (n == 0 || rho == 0) {
            g = Eigen::Vector3d(0, 0, 1);
        } else {
            g = Eigen::Vector3d(q / n * p.x() / rho, q / n * p.y() / rho, p.z() / n);
        }
        return n - r;
    }
};

template <class P>
P make_policy(const hexgen::Box& box, int size_hint);

template <>
inline hexgen::CubeCell make_policy<hexgen::CubeCell>(const hexgen::Box& box, int size_hint) {
    hexgen::CubeCellOptions o;
    o.max_roots = size_hint;
    return hexgen::CubeCell(box, o);
}
template <>
inline hexgen::RhombicCell make_policy<hexgen::RhombicCell>(const hexgen::Box& box, int size_hint) {
    hexgen::RhombicCellOptions o;
    o.target_roots = 4 * size_hint;
    return hexgen::RhombicCell(box, o);
}

inline hexgen::Box box_of(double lo, double hi) {
    hexgen::Box b;
    b.lo = hexgen::Point::Constant(lo);
    b.hi = hexgen::Point::Constant(hi);
    return b;
}

/// Parametric coordinates of world point x in the parallelepiped with VTK corners c.
inline Eigen::Vector3d parametric(const std::array<hexgen::Point, 8>& c, const hexgen::Point& x) {
    Eigen::Matrix3d A;
    A.col(0) = c[1] - c[0];
    A.col(1) = c[3] - c[0];
    A.col(2) = c[4] - c[0];
    return A.inverse() * (x - c[0]);
}
inline bool inside_closed(const std::array<hexgen::Point, 8>& c, const hexgen::Point& x, double tol = 1e-9) {
    const Eigen::Vector3d u = parametric(c, x);
    return (u.array() >= -tol).all() && (u.array() <= 1 + tol).all();
}
inline double volume(const std::array<hexgen::Point, 8>& c) {
    Eigen::Matrix3d A;
    A.col(0) = c[1] - c[0];
    A.col(1) = c[3] - c[0];
    A.col(2) = c[4] - c[0];
    return A.determinant();
}

/// Brute force over all pairs of leaves: the number of pairs that touch with at least `need` corners of the
/// smaller on the closed bigger (1 vertex, 2 edge, 4 face) and differ by more than one level. Geometry in doubles.
template <class T>
std::size_t brute_force_violations(const T& tree, int need) {
    const auto leaves = tree.leaves();
    std::vector<std::array<hexgen::Point, 8>> corners(leaves.size());
    std::vector<hexgen::Box> boxes(leaves.size());
    for (std::size_t i = 0; i < leaves.size(); ++i) {
        corners[i] = tree.corners(static_cast<std::int32_t>(i));
        for (const auto& p : corners[i]) boxes[i].extend(p);
    }
    std::size_t bad = 0;
    for (std::size_t i = 0; i < leaves.size(); ++i)
        for (std::size_t j = 0; j < leaves.size(); ++j) {
            if (leaves[i].level < leaves[j].level + 2) continue;  // i is the smaller, at least 2 levels finer
            const double tol = 1e-9 * (boxes[j].diagonal());
            if ((boxes[i].lo.array() > boxes[j].hi.array() + tol).any() ||
                (boxes[j].lo.array() > boxes[i].hi.array() + tol).any())
                continue;
            int on = 0;
            for (const auto& p : corners[i]) on += inside_closed(corners[j], p, 1e-9);
            if (on >= need) ++bad;
        }
    return bad;
}

inline int need_of(hexgen::Connect k) {
    return k == hexgen::Connect::Face ? 4 : k == hexgen::Connect::Edge ? 2 : 1;
}

}  // namespace hexgen_test
