// Test helper (not library code): a uniform grid of cube roots refined as an octree, with the tree
// members the conform stage needs (leaf_mesh, split_leaves, balance, num_leaves), a strong (vertex)
// balance, and is_balanced. Handles are indices into `cells` (every cell ever made).
#pragma once
#include <array>
#include <cstdint>
#include <span>
#include <unordered_map>
#include <vector>

#include <hexgen/tree/leaf_mesh.hpp>

namespace hexgen_test {

struct GridKeyHash {
    std::size_t operator()(const hexgen::GridKey& k) const {
        std::uint64_t h = 1469598103934665603ull;
        for (auto v : k) h = (h ^ static_cast<std::uint64_t>(v)) * 1099511628211ull;
        return static_cast<std::size_t>(h ^ (h >> 31));
    }
};

class GridForest {
public:
    struct Cell {
        hexgen::GridKey min{};
        int level = 0;
        std::int64_t parent = -1;
        int root = 0;
        bool leaf = true;
    };

    GridForest(int nx, int ny, int nz, int max_level) : max_level_(max_level), n_{nx, ny, nz} {
        const std::int64_t R = size(0);
        for (int z = 0; z < nz; ++z)
            for (int y = 0; y < ny; ++y)
                for (int x = 0; x < nx; ++x) add({{x * R, y * R, z * R}, 0, -1, static_cast<int>(cells.size()), true});
        leaves_ = cells.size();
    }

    std::int64_t size(int level) const { return std::int64_t{1} << (max_level_ - level); }
    int max_level() const { return max_level_; }
    std::size_t num_leaves() const { return leaves_; }

    void split(std::int32_t handle) {
        if (!cells[handle].leaf) return;
        Cell c = cells[handle];
        if (c.level >= max_level_) return;
        cells[handle].leaf = false;
        const std::int64_t h = size(c.level + 1);
        for (int i = 0; i < 8; ++i) {
            const auto& cc = corner(i);
            add({{c.min[0] + cc[0] * h, c.min[1] + cc[1] * h, c.min[2] + cc[2] * h}, c.level + 1, handle, c.root, true});
        }
        leaves_ += 7;
    }
    void split_leaves(std::span<const std::int32_t> handles) {
        for (auto h : handles) split(h);
    }
    /// Leaf containing the point 2*key = q2 (doubled coordinates), or -1 outside.
    std::int32_t leaf_at_doubled(const hexgen::GridKey& q2) const {
        for (int a = 0; a < 3; ++a)
            if (q2[a] < 0 || q2[a] >= 2 * n_[a] * size(0)) return -1;
        for (int lv = 0; lv <= max_level_; ++lv) {
            const std::int64_t h = size(lv);
            hexgen::GridKey m{};
            for (int a = 0; a < 3; ++a) m[a] = (q2[a] / (2 * h)) * h;
            auto it = index_.find(key(m, lv));
            if (it == index_.end()) return -1;
            if (cells[it->second].leaf) return it->second;
        }
        return -1;
    }
    /// Strong 2:1 balance across faces, edges and vertices.
    void balance() {
        bool changed = true;
        while (changed) {
            changed = false;
            for (std::size_t i = 0; i < cells.size(); ++i) {
                if (!cells[i].leaf || cells[i].level < 2) continue;
                const Cell c = cells[i];
                const std::int64_t h = size(c.level);
                for (int dz = -1; dz <= 1; ++dz)
                    for (int dy = -1; dy <= 1; ++dy)
                        for (int dx = -1; dx <= 1; ++dx) {
                            if (!dx && !dy && !dz) continue;
                            const int d[3] = {dx, dy, dz};
                            hexgen::GridKey q{};
                            for (int a = 0; a < 3; ++a) q[a] = 2 * c.min[a] + h + d[a] * (h + 1);
                            const std::int32_t nb = leaf_at_doubled(q);
                            if (nb >= 0 && cells[nb].level < c.level - 1) {
                                split(nb);
                                changed = true;
                            }
                        }
            }
        }
    }
    bool is_balanced() const {
        for (std::size_t i = 0; i < cells.size(); ++i) {
            if (!cells[i].leaf) continue;
            const Cell& c = cells[i];
            const std::int64_t h = size(c.level);
            for (int dz = -1; dz <= 1; ++dz)
                for (int dy = -1; dy <= 1; ++dy)
                    for (int dx = -1; dx <= 1; ++dx) {
                        const int d[3] = {dx, dy, dz};
                        hexgen::GridKey q{};
                        for (int a = 0; a < 3; ++a) q[a] = 2 * c.min[a] + h + d[a] * (h + 1);
                        const std::int32_t nb = leaf_at_doubled(q);
                        if (nb >= 0 && cells[nb].level < c.level - 1) return false;
                    }
        }
        return true;
    }
    hexgen::LeafMesh leaf_mesh() const {
        hexgen::LeafMesh lm;
        lm.max_level = max_level_;
        lm.unit = 1.0 / static_cast<double>(size(0));
        std::unordered_map<hexgen::GridKey, hexgen::Index, GridKeyHash> vid;
        for (std::size_t i = 0; i < cells.size(); ++i) {
            const Cell& c = cells[i];
            if (!c.leaf) continue;
            const std::int64_t h = size(c.level);
            hexgen::Hex hx;
            for (int j = 0; j < 8; ++j) {
                const auto& cc = corner(j);
                hexgen::GridKey k{c.min[0] + cc[0] * h, c.min[1] + cc[1] * h, c.min[2] + cc[2] * h};
                auto [it, fresh] = vid.try_emplace(k, static_cast<hexgen::Index>(lm.keys.size()));
                if (fresh) {
                    lm.keys.push_back(k);
                    lm.points.push_back(lm.origin + lm.unit * hexgen::Point(double(k[0]), double(k[1]), double(k[2])));
                }
                hx[j] = it->second;
            }
            lm.hexes.push_back(hx);
            lm.level.push_back(static_cast<std::int8_t>(c.level));
            lm.leaf.push_back(static_cast<std::int32_t>(i));
            lm.parent.push_back(c.parent);
            lm.root.push_back(c.root);
        }
        return lm;
    }
    /// Leaf handles whose cell lies inside the box [lo, hi) of keys.
    std::vector<std::int32_t> leaves_in(const hexgen::GridKey& lo, const hexgen::GridKey& hi) const {
        std::vector<std::int32_t> out;
        for (std::size_t i = 0; i < cells.size(); ++i) {
            if (!cells[i].leaf) continue;
            bool in = true;
            for (int a = 0; a < 3; ++a) in = in && cells[i].min[a] >= lo[a] && cells[i].min[a] + size(cells[i].level) <= hi[a];
            if (in) out.push_back(static_cast<std::int32_t>(i));
        }
        return out;
    }
    /// Splits every leaf inside the box until its level is at least `level`.
    void refine_box_to(const hexgen::GridKey& lo, const hexgen::GridKey& hi, int level) {
        for (bool again = true; again;) {
            again = false;
            for (auto hnd : leaves_in(lo, hi))
                if (cells[hnd].level < level) {
                    split(hnd);
                    again = true;
                }
        }
    }
    /// Splits the leaf containing the key cell [k, k+1)^3 until it has the given level.
    void refine_point_to(const hexgen::GridKey& k, int level) {
        while (true) {
            const std::int32_t c = leaf_at_doubled({2 * k[0] + 1, 2 * k[1] + 1, 2 * k[2] + 1});
            if (c < 0 || cells[c].level >= level) return;
            split(c);
        }
    }
    void refine_all_to(int level) { refine_box_to({0, 0, 0}, {n_[0] * size(0), n_[1] * size(0), n_[2] * size(0)}, level); }
    std::array<double, 3> extent() const {
        return {double(n_[0]), double(n_[1]), double(n_[2])};
    }

    std::vector<Cell> cells;

private:
    static const std::array<int, 3>& corner(int j) {
        static const std::array<std::array<int, 3>, 8> c{{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}}};
        return c[j];
    }
    static hexgen::GridKey key(const hexgen::GridKey& m, int level) { return {m[0], m[1], m[2] * 64 + level}; }
    void add(const Cell& c) {
        index_[key(c.min, c.level)] = static_cast<std::int32_t>(cells.size());
        cells.push_back(c);
    }
    int max_level_;
    std::array<int, 3> n_;
    std::size_t leaves_ = 0;
    std::unordered_map<hexgen::GridKey, std::int32_t, GridKeyHash> index_;
};

}  // namespace hexgen_test
