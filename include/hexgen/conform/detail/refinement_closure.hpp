// hexgen/conform/detail/refinement_closure.hpp  (private)
// The refinement closure of the octree 2-refinement in one pass, on a hash map of cells instead of the tree:
// the smallest set of splits (for a fixed pairing offset per level and a fixed processing order) after which
//   (1) the leaves are strongly (vertex) 2:1 balanced,
//   (2) the block rule holds: at every level L, every region of split level-L cells (no split cell of another
//       region within two cells on every axis, see near_offsets: a gap of one coarse cell at least) is a union of 2x2x2
//       blocks of level-L cells aligned on the grid shifted by the region's offset (a 0/1 shift per axis, in
//       level-L cells); with offset 0 the blocks are the octree's sibling groups (and 2x2x2 groups of roots),
//       so the transition faces of every interface come in aligned 2x2 groups, as the block template needs
//       (two regions pillow disjoint coarse leaves, so their groups are independent), and
//   (3) every transition node is pillowable on the coarse side (node_patterns.hpp).
// Input: the LeafCells of axis-aligned cube leaves (already strongly balanced: the caller runs tree.balance()),
// and per level the block offset (-1 = not decided: chosen here per region, see below; >= 0: every region of
// the level uses it; with shifted_blocks = false always 0).
// Regions (per_region = true, the default): the split level-L cells of the input are grouped into regions
// (cells whose level-(L-1) parents touch, at least at a vertex, share a region: this covers every two cells
// within two cells of each other on every axis, and only merges more); each region takes the offset that needs the fewest extra
// splits for its own cells (ties -> the lowest code, 0 = octree siblings). A cell split by the closure joins
// the region of the cell that asked for it (its block-mate, or the fine cells of the node it fixes); a balance
// split joins a region near it, else starts one with the cheapest offset for its own block. When the
// stack is empty, regions that are near are merged: the smaller one takes the larger one's offset and requests
// its cells' blocks on that grid (splits only grow, so the union is again a union of blocks). per_region =
// false: one offset per level (the offset that needs the fewest extra splits for all the level's cells).
// Output: the split cells (map state Internal), counts per reason, the chosen offsets (per level: the offset of
// its largest region) and block_grid(): the offset of every split cell's region, for the templates. The
// caller splits the tree's leaves that the closure split (and, when a split made cell is split again, repeats
// on the next leaf mesh), then builds the templates.
// Processing: a stack of "this level-L cell must be split" requests. Splitting a cell requests its block-mates
// (rule 2) and the coarser cells around it that are more than one level coarser than its children (rule 1);
// a request for a cell covered by a coarser leaf first requests that leaf. When the stack is empty, the
// transition nodes whose octants changed are checked one by one; an unpillowable node requests the fewest
// coarse octants around it that make it pillowable, and the stack is drained again before the next node.
// Termination: requests only ever add splits and region merges only lower the number of regions; no split creates a level deeper than the leaf mesh's finest
// (block-mates and node fixes are at a level < finest, balance splits coarser cells), so the number of splits
// is bounded by the full refinement of the domain to the finest level, where every rule holds trivially.
#pragma once
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <vector>

#include "../../core/parallel.hpp"
#include "../node_patterns.hpp"
#include "../transition_analysis.hpp"
#include "key_map.hpp"

HEXGEN_NAMESPACE_BEGIN
namespace detail {

/// Cell states by key: FlatKeyMap with an empty marker outside the states (get / set name the closure's use).
class CellStateMap : public GridCellMap<INT32_MIN> {
public:
    static constexpr std::int32_t empty = INT32_MIN;
    static constexpr std::int32_t internal = -1;  ///< the cell is split
    static constexpr std::int32_t new_leaf = -2;  ///< a leaf made by the closure (>= 0: original leaf index)
    static constexpr std::int32_t new_domain_leaf = -4;  ///< a leaf made by the closure inside the domain
                                                         ///< (RefinementClosure::domain; only with a domain)
    static constexpr std::int32_t erased = -3;    ///< stored for a cell removed again (reads as empty; the
                                                  ///< maps have no erase: the lookahead's undo writes this)
    using GridCellMap::GridCellMap;
    std::int32_t get(const GridKey& m, int L) const {
        const std::int32_t v = find(m, L);
        return v == erased ? empty : v;
    }
    /// Sets the state of the level-L cell at m; returns the previous state (empty if it was absent).
    std::int32_t set(const GridKey& m, int L, std::int32_t v) {
        const std::int32_t o = assign(m, L, v == empty ? erased : v);
        return o == erased ? empty : o;
    }
};

/// Block offset of one level: bit a = shift along axis a; -1 = undecided.
using BlockOffsets = std::vector<std::int8_t>;

/// The block offset of every split cell, for the templates: per level one offset, or (levels whose regions have
/// different offsets, level entry -2) the offset of each split cell of the level.
class BlockGrid {
public:
    BlockGrid() = default;
    explicit BlockGrid(const BlockOffsets& per_level) : level_(per_level) {}
    BlockGrid(std::vector<std::int8_t> level, GridCellMap<INT32_MIN> cells) : level_(std::move(level)), cells_(std::move(cells)) {}
    /// Offset of the region of the split level-L cell with min corner m (0 for levels not listed).
    int offset(const GridKey& m, int L) const {
        if (L < 0 || L >= static_cast<int>(level_.size())) return 0;
        const std::int8_t o = level_[L];
        if (o >= 0) return o;
        if (o == -1) return 0;
        const std::int32_t v = cells_.find(m, L);
        HEXGEN_ASSERT(v != INT32_MIN, "a split cell of a level with several block offsets has its offset");
        return v == INT32_MIN ? 0 : v;
    }
    /// Levels with more than one offset.
    int mixed_levels() const { return static_cast<int>(std::count(level_.begin(), level_.end(), std::int8_t{-2})); }

private:
    std::vector<std::int8_t> level_;
    GridCellMap<INT32_MIN> cells_{GridKey{0, 0, 0}, GridKey{0, 0, 0}, 1};
};

class RefinementClosure {
public:
    enum class Reason : std::uint8_t { balance, pairing, non_manifold };
    enum class State : std::uint8_t { leaf, internal, coarser, outside };

    std::int64_t balance_splits = 0, pairing_splits = 0, non_manifold_splits = 0;
    /// Splits of cells inside the domain (counted only with a domain, see `domain`).
    std::int64_t domain_splits = 0;
    /// Optional domain: per input leaf (index of the LeafCells) 1 = inside. Empty (the default): no domain.
    /// With a domain, the lookahead (and the caller's offset trial) minimise the splits of cells inside it
    /// first (a cell is inside when the input leaf it lies in is), the splits in all as the tie-break, and a
    /// bounded trial is stopped at its bound of domain splits. Set before run().
    std::vector<std::uint8_t> domain;

    RefinementClosure(const LeafCells& lc, BlockOffsets& offsets, int threads = 1, bool shifted_blocks = true,
                      bool per_region = true)
        : lc_(lc), M_(lc.max_level), lo_(cell_key_box(lc, true)), hi_(cell_key_box(lc, false)),
          cells_(lo_, hi_, lc.corner.size() + lc.corner.size() / 2 + 16), offsets_(&offsets), threads_(threads),
          shifted_(shifted_blocks), per_region_(per_region && shifted_blocks), region_(lo_, hi_, lc.corner.size() / 4 + 16) {
        if (!lc.axis_cubes) throw Error("conform: leaves are not axis-aligned cubes of their level's size (octree cells expected)");
        if (static_cast<int>(offsets_->size()) < M_ + 1) offsets_->resize(M_ + 1, -1);
        internal_by_level_.resize(M_ + 1);
        const Index nc = lc.num_leaves();
        for (Index c = 0; c < nc; ++c) cells_.set(lc.corner[c], lc.level[c], static_cast<std::int32_t>(c));
        // the internal ancestors of the leaves
        for (Index c = 0; c < nc; ++c) {
            GridKey m = lc.corner[c];
            for (int L = lc.level[c] - 1; L >= 0; --L) {
                m = align(m, L);
                if (cells_.set(m, L, CellStateMap::internal) != CellStateMap::empty) break;
                internal_by_level_[L].push_back(m);
            }
        }
        level_region_.assign(M_ + 1, -1);
        for (int L = 0; L < M_; ++L) {
            if (internal_by_level_[L].empty()) continue;
            if (per_region_) {
                init_regions(L);
                continue;
            }
            if ((*offsets_)[L] < 0) (*offsets_)[L] = static_cast<std::int8_t>(shifted_ ? choose_offset(internal_by_level_[L], L) : 0);
            level_region(L);
        }
    }

    /// Runs the closure to its fixed point.
    void run() {
        if (!domain.empty() && domain.size() != static_cast<std::size_t>(lc_.num_leaves()))
            throw Error("conform: the closure's domain flags do not match its leaves");
        // rule (2) on the refined cells of the input: the block-mates of every split cell, in order; mates that
        // are split already or outside the domain are left out (found in parallel): drain() would skip them,
        // since cells only ever become split, so the result is that of requesting all of them
        for (int L = 0; L < M_; ++L) {
            const auto& cells = internal_by_level_[L];
            if (cells.empty()) continue;
            const std::int64_t h = size(L);
            const int blocks = std::max(1, std::min(resolve_threads(threads_), static_cast<int>(cells.size() / 8192) + 1));
            std::vector<std::vector<Request>> part(blocks);
            parallel_blocks(cells.size(), blocks, [&](std::size_t lo, std::size_t hi, int b) {
                for (std::size_t i = lo; i < hi; ++i) {
                    const GridKey& m = cells[i];
                    const int r = per_region_ ? region_root(region_at(m, L)) : level_region_[L];
                    const GridKey f = block_first(m, L, roffset_[r]);
                    for (int j = 0; j < 8; ++j) {
                        const GridKey q{f[0] + (j & 1) * h, f[1] + ((j >> 1) & 1) * h, f[2] + ((j >> 2) & 1) * h};
                        if (q == m || !inside(q, h) || cells_.get(q, L) == CellStateMap::internal) continue;
                        part[b].push_back({q, L, Reason::pairing, r});
                    }
                }
            }, 8192);
            for (const auto& pv : part) stack_.insert(stack_.end(), pv.begin(), pv.end());
        }
        drain();
        // transition nodes of the (partly closed) input: corners of the original leaves' transition faces
        const Index nc = lc_.num_leaves();
        std::vector<std::uint8_t> mask(nc, 0);
        parallel_for(static_cast<std::size_t>(nc), threads_, [&](std::size_t ci) {
            const Index c = static_cast<Index>(ci);
            const int L = lc_.level[c];
            if (L >= M_) return;
            const GridKey& m = lc_.corner[c];
            if (cells_.get(m, L) == CellStateMap::internal) return;  // split by the closure: its nodes are queued
            const std::int64_t h = size(L);
            std::uint8_t bits = 0;
            for (int f = 0; f < 6; ++f) {
                GridKey n = m;
                n[face_axis[f]] += face_sign[f] * h;
                if (inside(n, h) && cells_.get(n, L) == CellStateMap::internal) bits |= static_cast<std::uint8_t>(1u << f);
            }
            mask[c] = bits;
        }, 1024);
        for (Index c = 0; c < nc; ++c) {
            if (!mask[c]) continue;
            const GridKey& m = lc_.corner[c];
            const std::int64_t h = size(lc_.level[c]);
            for (int f = 0; f < 6; ++f)
                if ((mask[c] >> f) & 1)
                    for (int j = 0; j < 4; ++j) {
                        const auto& cc = hex_topology::corner_coords[hex_topology::faces[f][j]];
                        queue_node(GridKey{m[0] + cc[0] * h, m[1] + cc[1] * h, m[2] + cc[2] * h}, lc_.level[c]);
                    }
        }
        // the node batches, then touching regions merged (their new block requests drained, their changed nodes
        // checked), until no two regions of a level touch
        for (;;) {
            if (fix_nodes) check_nodes();
            else {
                nodes_.clear();
                queued_ = GridCellMap<>(lo_, hi_, 16);
            }
            if (!merge_touching_regions()) break;
            drain();
        }
    }

    /// The offset of every split cell's region (valid after run()).
    BlockGrid block_grid() const {
        if (!per_region_) {
            BlockOffsets level(M_ + 1, -1);
            for (int L = 0; L <= M_; ++L)
                if (level_region_[L] >= 0) level[L] = roffset_[level_region_[L]];
            return BlockGrid(level);
        }
        std::vector<std::int8_t> level(M_ + 1, -1);
        std::vector<int> largest(M_ + 1, -1);
        for (int r = 0; r < static_cast<int>(rparent_.size()); ++r) {
            if (rparent_[r] != r || rcells_[r].empty()) continue;
            const int L = rlevel_[r];
            if (level[L] == -1) level[L] = roffset_[r];
            else if (level[L] != roffset_[r]) level[L] = -2;
            if (largest[L] < 0 || rcells_[r].size() > rcells_[largest[L]].size()) largest[L] = r;
        }
        for (int L = 0; L <= M_; ++L)
            if (largest[L] >= 0) (*offsets_)[L] = roffset_[largest[L]];
        std::size_t mixed = 0;
        for (int r = 0; r < static_cast<int>(rparent_.size()); ++r)
            if (rparent_[r] == r && level[rlevel_[r]] == -2) mixed += rcells_[r].size();
        GridCellMap<INT32_MIN> cells(lo_, hi_, mixed + 16);
        for (int r = 0; r < static_cast<int>(rparent_.size()); ++r)
            if (rparent_[r] == r && level[rlevel_[r]] == -2)
                for (const GridKey& m : rcells_[r]) cells.assign(m, rlevel_[r], roffset_[r]);
        return BlockGrid(std::move(level), std::move(cells));
    }
    /// Regions of split cells at the end of run() (merged regions counted once; per_region = false: levels).
    int num_regions() const {
        if (!per_region_) return static_cast<int>(std::count_if(level_region_.begin(), level_region_.end(), [](int r) { return r >= 0; }));
        int n = 0;
        for (int r = 0; r < static_cast<int>(rparent_.size()); ++r) n += rparent_[r] == r && !rcells_[r].empty();
        return n;
    }

private:
    // batches of changed nodes, each checked in key order (as one serial pass would): the nodes that are
    // unpillowable at the start of the batch are found in parallel (a pure check); a node is checked again
    // in the pass only if it is one of those or a fix earlier in the pass changed its octants (split()
    // queues every node it changes: those are looked up in the sorted batch), so the result is that of
    // checking every node in order, on any thread count
    void check_nodes() {
        while (!nodes_.empty() && !past_bound()) {
            std::vector<NodeRef> batch;
            batch.swap(nodes_);
            queued_ = GridCellMap<>(lo_, hi_, 16);
            const std::size_t half = batch.size() / 2;
            parallel_for(2, batch.size() > 65536 ? threads_ : 1, [&](std::size_t part) {
                if (part == 0) std::sort(batch.begin(), batch.begin() + static_cast<std::ptrdiff_t>(half));
                else std::sort(batch.begin() + static_cast<std::ptrdiff_t>(half), batch.end());
            }, 1);
            std::inplace_merge(batch.begin(), batch.begin() + static_cast<std::ptrdiff_t>(half), batch.end());
            batch.erase(std::unique(batch.begin(), batch.end()), batch.end());
            std::vector<std::uint8_t> check(batch.size(), 0);
            parallel_for(batch.size(), threads_, [&](std::size_t i) { check[i] = unpillowable(batch[i].k, batch[i].level) ? 1 : 0; }, 4096);
            for (std::size_t i = 0; i < batch.size(); ++i) {
                if (!check[i]) continue;
                if (past_bound()) return;
                const std::size_t queued = nodes_.size();
                fix_node(batch[i].k, batch[i].level);
                drain();
                for (std::size_t q = queued; q < nodes_.size(); ++q) {
                    const auto it = std::lower_bound(batch.begin() + static_cast<std::ptrdiff_t>(i) + 1, batch.end(), nodes_[q]);
                    if (it != batch.end() && *it == nodes_[q]) check[static_cast<std::size_t>(it - batch.begin())] = 1;
                }
            }
        }
    }

public:

    /// True if the level-L cell with min corner m was split (in the input or by the closure).
    bool is_internal(const GridKey& m, int L) const { return cells_.get(m, L) == CellStateMap::internal; }
    /// Leaf cells (of the input) that the closure split.
    std::vector<Index> original_splits() const {
        std::vector<Index> out;
        for (Index c = 0; c < lc_.num_leaves(); ++c)
            if (cells_.get(lc_.corner[c], lc_.level[c]) == CellStateMap::internal) out.push_back(c);
        return out;
    }
    /// True if a cell made by the closure was split again (the caller needs another pass on the tree).
    bool deeper_splits() const { return deeper_; }
    std::int64_t total_splits() const { return balance_splits + pairing_splits + non_manifold_splits; }

private:
    struct Request {
        GridKey m;
        int level;
        Reason why;
        int region = -1;  ///< region the cell joins when split (-1: a region it touches, or a new one)
    };
    struct NodeRef {
        GridKey k;
        int level;
        bool operator<(const NodeRef& o) const {
            if (level != o.level) return level < o.level;
            if (k[0] != o.k[0]) return k[0] < o.k[0];
            if (k[1] != o.k[1]) return k[1] < o.k[1];
            return k[2] < o.k[2];
        }
        bool operator==(const NodeRef& o) const { return level == o.level && k[0] == o.k[0] && k[1] == o.k[1] && k[2] == o.k[2]; }
    };

    std::int64_t size(int L) const { return std::int64_t{1} << (M_ - L); }
    GridKey align(const GridKey& p, int L) const {
        const std::int64_t h = size(L);
        GridKey m;
        for (int a = 0; a < 3; ++a) {
            const std::int64_t d = p[a] - lo_[a];
            m[a] = lo_[a] + (d >= 0 ? d / h : -((-d + h - 1) / h)) * h;
        }
        return m;
    }
    bool inside(const GridKey& m, std::int64_t h) const {
        for (int a = 0; a < 3; ++a)
            if (m[a] < lo_[a] || m[a] + h > hi_[a]) return false;
        return true;
    }
    /// State of the level-L cell at min corner m; for `coarser`, cm / cl receive the covering leaf.
    State state(const GridKey& m, int L, GridKey* cm = nullptr, int* cl = nullptr) const {
        if (!inside(m, size(L))) return State::outside;
        const std::int32_t s = cells_.get(m, L);
        if (s == CellStateMap::internal) return State::internal;
        if (s != CellStateMap::empty) return State::leaf;
        for (int l = L - 1; l >= 0; --l) {
            const GridKey a = align(m, l);
            const std::int32_t t = cells_.get(a, l);
            if (t == CellStateMap::empty) continue;
            HEXGEN_ASSERT(t != CellStateMap::internal, "an internal cell has all its children");
            if (cm) *cm = a;
            if (cl) *cl = l;
            return State::coarser;
        }
        HEXGEN_ASSERT(false, "every cell inside the domain is covered by a leaf");
        return State::outside;
    }
    /// Index of the level-L cell with min corner m along axis a, in level-L cells from the domain corner.
    std::int64_t cell_index(const GridKey& m, int L, int a) const { return (m[a] - lo_[a]) / size(L); }

    /// The offset (0..7) that needs the fewest extra splits to complete the blocks of `cells` (level L).
    int choose_offset(const std::vector<GridKey>& cells, int L) const {
        const std::int64_t h = size(L);
        std::int64_t best_cost = -1;
        int best = 0;
        for (int o = 0; o < 8; ++o) {
            FlatKeyMap<CellKey> blocks(cells.size() / 4 + 16);
            std::int64_t cost = 0;
            for (const GridKey& m : cells) {
                GridKey b;
                for (int a = 0; a < 3; ++a) b[a] = (cell_index(m, L, a) + ((o >> a) & 1)) >> 1;
                const CellKey bk{b[0], b[1], b[2], 0};
                if (blocks.find(bk) != invalid_index) continue;
                blocks.insert(bk, 0);
                for (int j = 0; j < 8; ++j) {
                    GridKey q;
                    for (int a = 0; a < 3; ++a) q[a] = lo_[a] + (2 * b[a] - ((o >> a) & 1) + ((j >> a) & 1)) * h;
                    const State s = state(q, L);
                    cost += s == State::leaf ? 1 : s == State::coarser ? 9 : 0;
                }
                if (best_cost >= 0 && cost >= best_cost) break;
            }
            if (best_cost < 0 || cost < best_cost) {
                best_cost = cost;
                best = o;
            }
            if (best_cost == 0) break;
        }
        return best;
    }

    /// Min corner of the first cell of the level-L block on the grid shifted by o that contains the cell at m.
    GridKey block_first(const GridKey& m, int L, int o) const {
        GridKey q;
        for (int a = 0; a < 3; ++a) {
            const std::int64_t i = cell_index(m, L, a);
            q[a] = lo_[a] + (((i + ((o >> a) & 1)) & ~std::int64_t{1}) - ((o >> a) & 1)) * size(L);
        }
        return q;
    }
    /// Splits the block rule needs to make the block starting at b all split (coarser leaves count 9).
    int block_cost(const GridKey& b, int L) const {
        const std::int64_t h = size(L);
        int c = 0;
        for (int j = 0; j < 8; ++j) {
            const GridKey q{b[0] + (j & 1) * h, b[1] + ((j >> 1) & 1) * h, b[2] + ((j >> 2) & 1) * h};
            const State s = state(q, L);
            c += s == State::leaf ? 1 : s == State::coarser ? 9 : 0;
        }
        return c;
    }

    /// Requests the block-mates of the level-L cell at m in region r (on r's grid).
    void request_block(const GridKey& m, int L, int r) {
        const GridKey b = block_first(m, L, roffset_[r]);
        const std::int64_t h = size(L);
        for (int j = 0; j < 8; ++j) {
            const GridKey q{b[0] + (j & 1) * h, b[1] + ((j >> 1) & 1) * h, b[2] + ((j >> 2) & 1) * h};
            if (q == m) continue;
            stack_.push_back({q, L, Reason::pairing, r});
        }
    }

    // ---- regions (union-find; a region's cells are listed at its root) ----
    int new_region(int L, int offset) {
        const int r = static_cast<int>(rparent_.size());
        rparent_.push_back(r);
        roffset_.push_back(static_cast<std::int8_t>(offset));
        rlevel_.push_back(static_cast<std::int8_t>(L));
        rcells_.emplace_back();
        return r;
    }
    /// Root of region r (read-only: safe in parallel while no region is merged).
    int region_root(int r) const {
        HEXGEN_ASSERT(r >= 0, "every split cell has a region");
        while (rparent_[r] != r) r = rparent_[r];
        return r;
    }
    int find_region(int r) {
        const int root = region_root(r);
        while (rparent_[r] != root) {
            const int next = rparent_[r];
            rparent_[r] = root;
            r = next;
        }
        return root;
    }
    /// The one region of level L (per_region = false).
    int level_region(int L) {
        if (level_region_[L] < 0) {
            if ((*offsets_)[L] < 0) (*offsets_)[L] = 0;
            level_region_[L] = new_region(L, (*offsets_)[L]);
        }
        return level_region_[L];
    }
    void label(const GridKey& m, int L, int r) {
        if (!per_region_) return;  // one region per level: nothing to look up
        const std::int32_t prev = region_.assign(m, L, r);
        rcells_[r].push_back(m);
        if (simulating_) {
            undo_.push_back({m, static_cast<std::int8_t>(L), Undo::region, prev});
            undo_.push_back({m, static_cast<std::int8_t>(L), Undo::region_cell, r});
        }
    }
    /// The region id of the split level-L cell at m (INT32_MIN: none).
    std::int32_t region_at(const GridKey& m, int L) const {
        const std::int32_t v = region_.find(m, L);
        return v == CellStateMap::erased ? INT32_MIN : v;
    }
    /// Initial regions of level L: the split cells grouped by touching parents, each with its cheapest offset.
    void init_regions(int L) {
        const auto& cells = internal_by_level_[L];
        const std::int64_t H = 2 * size(L);
        GridCellMap<> group(lo_, hi_, cells.size() / 2 + 16, false);
        std::vector<GridKey> parent;
        std::vector<Index> of_cell(cells.size());
        for (std::size_t i = 0; i < cells.size(); ++i) {
            const GridKey P = align(cells[i], L - 1);
            const Index g = group.insert(P, 0, static_cast<Index>(parent.size()));
            if (g == static_cast<Index>(parent.size())) parent.push_back(P);
            of_cell[i] = g;
        }
        std::vector<Index> up(parent.size());
        for (std::size_t g = 0; g < up.size(); ++g) up[g] = static_cast<Index>(g);
        auto root = [&](Index g) {
            while (up[g] != g) g = up[g] = up[up[g]];
            return g;
        };
        for (std::size_t g = 0; g < parent.size(); ++g)
            for (int d = 14; d < 27; ++d) {  // the 13 neighbours after the centre (the others find this one)
                const GridKey Q{parent[g][0] + (d % 3 - 1) * H, parent[g][1] + ((d / 3) % 3 - 1) * H, parent[g][2] + (d / 9 - 1) * H};
                const Index q = group.find(Q);
                if (q == invalid_index) continue;
                const Index a = root(static_cast<Index>(g)), b = root(q);
                if (a != b) up[std::max(a, b)] = std::min(a, b);
            }
        std::vector<int> reg(parent.size(), -1);
        std::vector<std::vector<GridKey>> members;
        for (std::size_t i = 0; i < cells.size(); ++i) {
            const Index g = root(of_cell[i]);
            if (reg[g] < 0) {
                reg[g] = static_cast<int>(members.size());
                members.emplace_back();
            }
            members[reg[g]].push_back(cells[i]);
        }
        int largest = -1;
        for (auto& mem : members) {
            const int off = (*offsets_)[L] >= 0 ? (*offsets_)[L] : choose_offset(mem, L);
            const int r = new_region(L, off);
            for (const GridKey& m : mem) region_.assign(m, L, r);
            rcells_[r] = std::move(mem);
            if (largest < 0 || rcells_[r].size() > rcells_[largest].size()) largest = r;
        }
        if ((*offsets_)[L] < 0 && largest >= 0) (*offsets_)[L] = roffset_[largest];
    }
    /// A region of a split level-L cell near the cell at m (-1 if none; near: see near_offsets).
    int touching_region(const GridKey& m, int L) {
        const std::int64_t h = size(L);
        for (const auto& d : near_offsets()) {
            const std::int32_t v = region_at(GridKey{m[0] + d[0] * h, m[1] + d[1] * h, m[2] + d[2] * h}, L);
            if (v != INT32_MIN) return find_region(v);
        }
        return -1;
    }
    /// Cell offsets (in cells) at which a split cell of another region must not lie: index differences of at
    /// most 2 on every axis, i.e. a gap of at most one coarse cell. Two regions that far apart could put one
    /// coarse leaf between their transition faces (even touching it only at a vertex), and with different block
    /// offsets the gap can be one cell wide, which one grid never gives: the two pillow slabs would meet inside
    /// it. Regions with a gap of two cells or more pillow disjoint coarse leaves. Nearest offsets first.
    static const std::vector<std::array<int, 3>>& near_offsets() {
        static const std::vector<std::array<int, 3>> v = [] {
            std::vector<std::array<int, 3>> o;
            for (int r = 1; r <= 2; ++r)
                for (int z = -r; z <= r; ++z)
                    for (int y = -r; y <= r; ++y)
                        for (int x = -r; x <= r; ++x)
                            if (std::max({std::abs(x), std::abs(y), std::abs(z)}) == r) o.push_back({x, y, z});
            return o;
        }();
        return v;
    }
    /// The offset whose block around the level-L cell at m needs the fewest splits (ties: the lowest).
    int cheapest_offset(const GridKey& m, int L) const {
        int best = 0, best_cost = INT32_MAX;
        for (int o = 0; o < 8; ++o) {
            const int c = block_cost(block_first(m, L, o), L);
            if (c < best_cost) {
                best_cost = c;
                best = o;
            }
        }
        return best;
    }
    /// Merges regions a and b (roots of one level): the larger one's offset stays; if the smaller one's differs,
    /// the blocks of its cells on the larger one's grid are requested.
    void merge_regions(int a, int b) {
        if (rcells_[a].size() < rcells_[b].size()) std::swap(a, b);
        if (roffset_[a] != roffset_[b])
            for (const GridKey& m : rcells_[b]) request_block(m, rlevel_[b], a);
        rparent_[b] = a;
        rcells_[a].insert(rcells_[a].end(), rcells_[b].begin(), rcells_[b].end());
        std::vector<GridKey>().swap(rcells_[b]);
    }
    /// Merges every two regions of a level that are near (near_offsets); true if any were merged. Only the
    /// cells of regions other than the largest of their level are looked at (every near pair has one).
    bool merge_touching_regions() {
        if (!per_region_) return false;
        bool merged = false;
        std::vector<int> roots;
        std::vector<int> largest(M_ + 1, -1);
        for (int r = 0; r < static_cast<int>(rparent_.size()); ++r) {
            if (rparent_[r] != r || rcells_[r].empty()) continue;
            roots.push_back(r);
            int& g = largest[rlevel_[r]];
            if (g < 0 || rcells_[r].size() > rcells_[g].size()) g = r;
        }
        for (int r : roots) {
            const int L = rlevel_[r];
            if (r == largest[L] || rparent_[r] != r) continue;
            const std::vector<GridKey> mine = rcells_[r];
            const std::int64_t h = size(L);
            for (const GridKey& m : mine)
                for (const auto& d : near_offsets()) {
                    const std::int32_t v = region_at(GridKey{m[0] + d[0] * h, m[1] + d[1] * h, m[2] + d[2] * h}, L);
                    if (v == INT32_MIN) continue;
                    const int a = find_region(v), b = find_region(r);
                    if (a == b) continue;
                    merge_regions(a, b);
                    merged = true;
                }
        }
        return merged;
    }

    void split(const GridKey& m, int L, Reason why, std::int32_t old, int region) {
        HEXGEN_ASSERT(L < M_, "the closure never splits a finest cell");
        {
            const std::int32_t prev = cells_.set(m, L, CellStateMap::internal);
            if (simulating_) undo_.push_back({m, static_cast<std::int8_t>(L), Undo::cell, prev});
        }
        int r;
        if (!per_region_) {
            r = level_region(L);
        } else {
            r = region >= 0 ? find_region(region) : touching_region(m, L);
            if (r < 0) r = new_region(L, cheapest_offset(m, L));
        }
        label(m, L, r);
        if (old == CellStateMap::new_leaf || old == CellStateMap::new_domain_leaf) deeper_ = true;
        (why == Reason::balance ? balance_splits : why == Reason::pairing ? pairing_splits : non_manifold_splits) += 1;
        const bool in_domain = !domain.empty() && (old >= 0 ? domain[static_cast<std::size_t>(old)] != 0 : old == CellStateMap::new_domain_leaf);
        domain_splits += in_domain;
        const std::int32_t child = in_domain ? CellStateMap::new_domain_leaf : CellStateMap::new_leaf;
        const std::int64_t h = size(L), c = h / 2;
        for (int j = 0; j < 8; ++j) {
            const GridKey q{m[0] + (j & 1) * c, m[1] + ((j >> 1) & 1) * c, m[2] + ((j >> 2) & 1) * c};
            const std::int32_t prev = cells_.set(q, L + 1, child);
            if (simulating_) undo_.push_back({q, static_cast<std::int8_t>(L + 1), Undo::cell, prev});
        }
        // rule (1): the level-L cells around must exist (children at L+1 see at most level L)
        for (int d = 0; d < 27; ++d)
            if (d != 13) cells_.prefetch(GridKey{m[0] + (d % 3 - 1) * h, m[1] + ((d / 3) % 3 - 1) * h, m[2] + (d / 9 - 1) * h}, L);
        for (int d = 0; d < 27; ++d) {
            if (d == 13) continue;
            GridKey n{m[0] + (d % 3 - 1) * h, m[1] + ((d / 3) % 3 - 1) * h, m[2] + (d / 9 - 1) * h};
            GridKey cm;
            int cl = 0;
            if (state(n, L, &cm, &cl) == State::coarser) stack_.push_back({cm, cl, Reason::balance});
        }
        // rule (2)
        request_block(m, L, r);
        // nodes whose octants changed: the cell's corners (level L) and its children's grid (level L+1)
        for (int j = 0; j < 8; ++j) queue_node(GridKey{m[0] + (j & 1) * h, m[1] + ((j >> 1) & 1) * h, m[2] + ((j >> 2) & 1) * h}, L);
        if (L + 1 < M_)
            for (int d = 0; d < 27; ++d) {
                if (d == 13) continue;
                queue_node(GridKey{m[0] + (d % 3) * c, m[1] + ((d / 3) % 3) * c, m[2] + (d / 9) * c}, L + 1);
            }
    }

    /// Queues a node whose octants changed for the next batch (once: nodes_ holds distinct nodes, so a node
    /// queued again by a later fix of the same pass is already there, and was already marked for a re-check
    /// in the current batch if it lies after that earlier fix).
    void queue_node(const GridKey& k, int L) {
        const std::size_t before = queued_.size();
        queued_.insert(k, L, 0);
        if (queued_.size() != before) nodes_.push_back({k, L});
    }

    void drain() {
        while (!stack_.empty() && !past_bound()) {
            const Request r = stack_.back();
            stack_.pop_back();
            if (!stack_.empty()) cells_.prefetch(stack_.back().m, stack_.back().level);
            if (!inside(r.m, size(r.level))) continue;
            const std::int32_t s = cells_.get(r.m, r.level);
            if (s == CellStateMap::internal) continue;
            if (s != CellStateMap::empty) {
                split(r.m, r.level, r.why, s, r.region);
                continue;
            }
            GridKey cm;
            int cl = 0;
            if (state(r.m, r.level, &cm, &cl) != State::coarser) continue;
            stack_.push_back(r);
            stack_.push_back({cm, cl, Reason::balance});
        }
    }

    /// True if the node with key K is a transition node of interface L that is not pillowable (read-only).
    /// The 8 cells around the node with key K on interface L and their states (1 fine, 0 coarse, -1 outside);
    /// false when it is not a transition node of L (a coarser cell around it, or not both fine and coarse).
    bool node_octants(const GridKey& K, int L, std::array<std::int8_t, 8>& st, std::array<GridKey, 8>& cell) const {
        const std::int64_t h = size(L);
        bool fine = false, coarse = false;
        for (int o = 0; o < 8; ++o) {
            GridKey m;
            for (int a = 0; a < 3; ++a) m[a] = K[a] + (((o >> a) & 1) ? 0 : -h);
            cell[o] = m;
            const State s = state(m, L);
            if (s == State::coarser) return false;
            st[o] = s == State::outside ? -1 : s == State::internal ? 1 : 0;
            fine = fine || st[o] == 1;
            coarse = coarse || st[o] == 0;
        }
        return fine && coarse;
    }

    bool unpillowable(const GridKey& K, int L) const {
        const int p = transition_pattern(K, L);
        return p == -2 || (p >= 0 && !node_pattern(static_cast<std::uint8_t>(p)).pillowable);
    }

public:
    /// The refined-octant pattern (bit o = octant o split, node_patterns.hpp) of the node with key K on interface L,
    /// octants outside the domain mirrored; -1 when K is not a transition node of L, -2 when the domain is too thin
    /// for the mirror rule there (read-only).
    int transition_pattern(const GridKey& K, int L) const {
        const std::int64_t h = size(L);
        std::array<std::int8_t, 8> st{};
        std::array<GridKey, 8> cell{};
        if (!node_octants(K, L, st, cell)) return -1;
        unsigned p = 0;
        for (int o = 0; o < 8; ++o) {
            int src = o;
            if (st[o] < 0) {
                for (int a = 0; a < 3; ++a)
                    if (cell[o][a] < lo_[a] || cell[o][a] + h > hi_[a]) src ^= 1 << a;
                if (st[src] < 0) return -2;  // fix_node reports the error
            }
            if (st[src] == 1) p |= 1u << o;
        }
        return static_cast<int>(p);
    }
    /// > 0: unpillowable nodes are fixed with a lookahead (see lookahead()) while the splits it tries stay within
    /// this many in all (ConformOptions::fix_lookahead_budget); 0: the block-cost estimate alone.
    /// Set before run().
    std::int64_t lookahead_budget = 0;
    /// Node fixes that used the lookahead, and those where it chose differently from the estimate.
    std::int64_t lookahead_fixes() const { return lookahead_fixes_; }
    std::int64_t lookahead_changed() const { return lookahead_changed_; }
    /// false: the lookahead runs every trial to its fixed point (every_trial(); the reference for the bounded
    /// deepening(), which makes the same choices with far fewer tried splits). Set before run().
    bool bounded_lookahead = true;
    /// false: the closure skips rule (3) (no node is checked; only for measuring what rule (3) costs: the
    /// result is then not pillowable in general). Set before run().
    bool fix_nodes = true;

private:

    /// Checks the node with key K on interface L; an unpillowable one requests the fewest coarse octants.
    void fix_node(const GridKey& K, int L) {
        const std::int64_t h = size(L);
        std::array<std::int8_t, 8> st{};
        std::array<GridKey, 8> cell{};
        if (!node_octants(K, L, st, cell)) return;
        std::array<int, 8> src{};
        for (int o = 0; o < 8; ++o) {
            src[o] = o;
            if (st[o] >= 0) continue;
            for (int a = 0; a < 3; ++a)
                if (cell[o][a] < lo_[a] || cell[o][a] + h > hi_[a]) src[o] ^= 1 << a;
            if (st[src[o]] < 0) throw Error("conform: domain too thin for the mirror rule at a boundary node");
        }
        auto pattern = [&](unsigned extra) {
            unsigned p = 0;
            for (int o = 0; o < 8; ++o)
                if (st[src[o]] == 1 || ((extra >> src[o]) & 1)) p |= 1u << o;
            return static_cast<std::uint8_t>(p);
        };
        if (node_pattern(pattern(0)).pillowable) return;
        // the region the new splits join: that of the node's fine cells
        int r = per_region_ ? -1 : level_region(L);
        for (int o = 0; o < 8 && r < 0; ++o)
            if (st[o] == 1) r = find_region(region_at(cell[o], L));
        HEXGEN_ASSERT(r >= 0, "a transition node has a split cell around it");
        unsigned coarse_set = 0;
        std::array<GridKey, 8> block{};
        std::array<int, 8> cost{};
        for (int o = 0; o < 8; ++o)
            if (st[o] == 0) {
                coarse_set |= 1u << o;
                block[o] = block_first(cell[o], L, roffset_[r]);
                cost[o] = block_cost(block[o], L);
            }
        // the cheapest pillowable choice: fewest leaves the block rule then splits (blocks counted once),
        // then fewest octants, then the lowest octant mask
        unsigned best = 0;
        std::int64_t best_cost = INT64_MAX;
        int best_pop = 99;
        for (unsigned s = coarse_set; s; s = (s - 1) & coarse_set) {  // subsets of the coarse octants
            std::int64_t c = 0;
            for (int o = 0; o < 8; ++o) {
                if (!((s >> o) & 1)) continue;
                bool seen = false;
                for (int q = 0; q < o && !seen; ++q) seen = ((s >> q) & 1) && block[q] == block[o];
                if (!seen) c += cost[o];
            }
            const int pop = std::popcount(s);
            if (c > best_cost || (c == best_cost && (pop > best_pop || (pop == best_pop && s > best)))) continue;
            if (node_pattern(pattern(s)).pillowable) {
                best = s;
                best_cost = c;
                best_pop = pop;
            }
        }
        HEXGEN_ASSERT(best != 0, "refining every coarse octant always makes a node pillowable");
        if (simulating_) ++sim_fixes_;
        else if (lookahead_budget > 0) best = lookahead(best, coarse_set, pattern, cell, L, r);
        for (int o = 0; o < 8; ++o)
            if ((best >> o) & 1) stack_.push_back({cell[o], L, Reason::non_manifold, r});
    }

    /// Lookahead of fix_node (lookahead_budget > 0): the minimal pillowable choices of coarse octants (no
    /// pillowable proper subset; at most 8, the block-cost estimate's `greedy` choice first) are tried in turn:
    /// the closure splits the choice and runs the node rule of the cells it changes to its fixed point (by the
    /// estimate alone), counts the splits and undoes them (undo_ log: the maps get their old values back); the
    /// choice with the fewest splits wins (ties: the estimate's order). When the estimate's own choice makes
    /// no further node unpillowable it is kept without trying the others (its splits are then those of its
    /// blocks, which the estimate minimised). The estimate sees only the blocks of the node's own octants, so it
    /// cannot tell a fix that stops from one that makes the next node unpillowable (Fig. 6: a chain of 17
    /// edge touches along a staircase of blocks). The simulated splits are charged to lookahead_work_; past
    /// lookahead_budget the estimate alone decides.
    template <class PatternFn>
    unsigned lookahead(unsigned greedy, unsigned coarse_set, const PatternFn& pattern, const std::array<GridKey, 8>& cell, int L, int r) {
        if (lookahead_work_ >= lookahead_budget) return greedy;
        std::vector<unsigned> pill;
        for (unsigned s = coarse_set; s; s = (s - 1) & coarse_set)
            if (node_pattern(pattern(s)).pillowable) pill.push_back(s);
        std::vector<unsigned> cand{greedy};
        std::sort(pill.begin(), pill.end(), [](unsigned a, unsigned b) {
            return std::popcount(a) != std::popcount(b) ? std::popcount(a) < std::popcount(b) : a < b;
        });
        for (unsigned s : pill) {
            if (s == greedy || cand.size() >= 8) continue;
            bool minimal = true;
            for (unsigned t : pill) minimal = minimal && !(t != s && (t & s) == t);
            if (minimal) cand.push_back(s);
        }
        if (cand.size() < 2) return greedy;
        const unsigned best = bounded_lookahead ? deepening(cand, cell, L, r) : every_trial(cand, cell, L, r);
        ++lookahead_fixes_;
        if (best != greedy) ++lookahead_changed_;
        return best;
    }
    /// A lookahead trial's count: `primary` the splits minimised first (inside the domain with one, else all),
    /// `total` all splits (the tie-break with a domain).
    struct Trial {
        std::int64_t primary = INT64_MAX, total = INT64_MAX;
        bool operator<(const Trial& o) const { return primary != o.primary ? primary < o.primary : total < o.total; }
    };
    /// The estimate's choice is kept without the other trials when it makes no further fix and (with a domain)
    /// splits no domain cell: otherwise another choice could split fewer cells inside the domain.
    bool keeps_estimate(std::int64_t fixes, const Trial& t) const { return fixes == 0 && (domain.empty() || t.primary == 0); }
    /// The lookahead's choice among `cand` (cand[0] the estimate's) with every trial run to its fixed point: the
    /// fewest splits (Trial order), ties to the earlier candidate; the estimate's choice at once when
    /// keeps_estimate(). The reference for deepening() (bounded_lookahead = false).
    unsigned every_trial(const std::vector<unsigned>& cand, const std::array<GridKey, 8>& cell, int L, int r) {
        unsigned best = cand[0];
        Trial best_t;
        for (std::size_t i = 0; i < cand.size() && lookahead_work_ < lookahead_budget; ++i) {
            std::int64_t fixes = 0;
            const Trial t = simulate(cand[i], cell, L, r, fixes);
            lookahead_work_ += t.total + 1;
            if (t < best_t) {
                best_t = t;
                best = cand[i];
            }
            if (i == 0 && keeps_estimate(fixes, t)) break;
        }
        return best;
    }
    /// The same choice as every_trial() (while the budget lasts) by iterative deepening: in rounds with a growing
    /// bound B (32, 128, 512, ...), every candidate is tried with the trial stopped at B splits (of the primary
    /// count: inside the domain with one). A trial that ends below B has its exact counts; one stopped at B has
    /// at least B. The first round in which some candidate ends below B decides: the fewest splits among those
    /// (Trial order, ties to the earlier one), since every other has at least B. The estimate's choice is kept
    /// at once when keeps_estimate(); when its trial is stopped before any fix, it is run to its end to know
    /// that (a stopped trial's fixes are a prefix of the whole run's, so fixes > 0 at the stop means fixes > 0).
    /// The fixes of Fig. 6 and of the pipeline cascade for thousands of splits by the estimate's choice and end
    /// after 8-16 by another (armadillo: 106 k tried splits -> ~11 k). Past lookahead_budget: the best exact
    /// candidate so far, else the estimate's.
    unsigned deepening(const std::vector<unsigned>& cand, const std::array<GridKey, 8>& cell, int L, int r) {
        Trial exact0;  // the estimate's exact counts once run to its end (it is not run again)
        bool have0 = false;
        for (std::int64_t bound = 32;; bound *= 4) {
            unsigned best = cand[0];
            Trial best_t;
            for (std::size_t i = 0; i < cand.size(); ++i) {
                if (lookahead_work_ >= lookahead_budget) return best;
                std::int64_t fixes = 0;
                Trial t;
                if (i == 0 && have0) {
                    t = exact0;
                } else {
                    t = simulate(cand[i], cell, L, r, fixes, bound);
                    lookahead_work_ += t.total + 1;
                    if (i == 0 && t.primary >= bound && fixes == 0) {  // stopped before any fix: run it to its end
                        t = simulate(cand[i], cell, L, r, fixes);
                        lookahead_work_ += t.total + 1;
                        exact0 = t;
                        have0 = true;
                    }
                    if (i == 0 && keeps_estimate(fixes, t)) return cand[0];
                    if (i == 0 && t.primary < bound) {
                        exact0 = t;
                        have0 = true;
                    }
                }
                if (t.primary < bound && t < best_t) {
                    best_t = t;
                    best = cand[i];
                }
            }
            if (best_t.primary < INT64_MAX) return best;
        }
    }
    /// Splits the octants `choice` of the node's cells and runs the node rule to its fixed point, then restores
    /// the closure as it was; returns the splits it made (primary and total, see Trial), `fixes` the further
    /// node fixes. With bound < INT64_MAX the trial stops as soon as its primary count reaches `bound` (the
    /// primary count is then >= bound and both count only the splits made up to there).
    Trial simulate(unsigned choice, const std::array<GridKey, 8>& cell, int L, int r, std::int64_t& fixes,
                   std::int64_t bound = INT64_MAX) {
        std::vector<NodeRef> nodes;
        nodes.swap(nodes_);
        GridCellMap<> queued = std::move(queued_);
        queued_ = GridCellMap<>(lo_, hi_, 16);
        const std::int64_t counts[4] = {balance_splits, pairing_splits, non_manifold_splits, domain_splits};
        const bool deeper = deeper_;
        const std::vector<int> level_region = level_region_;
        const BlockOffsets offsets = *offsets_;
        const std::size_t regions = rparent_.size();
        const std::int64_t before = total_splits(), before_primary = primary_splits();
        sim_stop_ = bound == INT64_MAX ? INT64_MAX : before_primary + bound;
        simulating_ = true;
        sim_fixes_ = 0;
        undo_.clear();
        for (int o = 0; o < 8; ++o)
            if ((choice >> o) & 1) stack_.push_back({cell[o], L, Reason::non_manifold, r});
        drain();
        check_nodes();
        const Trial n{primary_splits() - before_primary, total_splits() - before};
        fixes = sim_fixes_;
        for (std::size_t i = undo_.size(); i-- > 0;) {
            const Undo& u = undo_[i];
            if (u.what == Undo::cell) cells_.set(u.m, u.level, u.old);
            else if (u.what == Undo::region) region_.assign(u.m, u.level, u.old == INT32_MIN ? CellStateMap::erased : u.old);
            else rcells_[u.old].pop_back();
        }
        undo_.clear();
        rparent_.resize(regions);
        roffset_.resize(regions);
        rlevel_.resize(regions);
        rcells_.resize(regions);
        for (std::size_t q = 0; q < regions; ++q) HEXGEN_ASSERT(rparent_[q] < static_cast<std::int32_t>(regions), "the lookahead merges no region");
        balance_splits = counts[0];
        pairing_splits = counts[1];
        non_manifold_splits = counts[2];
        domain_splits = counts[3];
        deeper_ = deeper;
        level_region_ = level_region;
        *offsets_ = offsets;
        nodes_.swap(nodes);
        queued_ = std::move(queued);
        stack_.clear();
        simulating_ = false;
        sim_stop_ = INT64_MAX;
        return n;
    }

    /// The key box tiled by the cells: lowest corner (low = true) or highest ({0,0,0} when empty).
    static GridKey cell_key_box(const LeafCells& lc, bool low) {
        GridKey b = low ? GridKey{INT64_MAX, INT64_MAX, INT64_MAX} : GridKey{INT64_MIN, INT64_MIN, INT64_MIN};
        for (Index c = 0; c < lc.num_leaves(); ++c) {
            const std::int64_t e = low ? 0 : lc.edge(c);
            for (int a = 0; a < 3; ++a) b[a] = low ? std::min(b[a], lc.corner[c][a]) : std::max(b[a], lc.corner[c][a] + e);
        }
        if (lc.corner.empty()) b = GridKey{0, 0, 0};
        return b;
    }

    const LeafCells& lc_;
    int M_;
    GridKey lo_{}, hi_{};
    CellStateMap cells_;
    BlockOffsets* offsets_;
    int threads_;
    bool shifted_ = true, per_region_ = true;
    GridCellMap<INT32_MIN> region_;  ///< region of every split cell (an id; its root is the region)
    std::vector<std::int32_t> rparent_;
    std::vector<std::int8_t> roffset_, rlevel_;
    std::vector<std::vector<GridKey>> rcells_;
    std::vector<int> level_region_;
    std::vector<std::vector<GridKey>> internal_by_level_;
    std::vector<Request> stack_;
    std::vector<NodeRef> nodes_;
    GridCellMap<> queued_{lo_, hi_, 16};  ///< the nodes in nodes_
    bool deeper_ = false;
    bool simulating_ = false;  ///< inside a lookahead trial: fixes its nodes by the estimate alone, logs its writes
    std::int64_t lookahead_work_ = 0, lookahead_fixes_ = 0, lookahead_changed_ = 0, sim_fixes_ = 0;
    std::int64_t sim_stop_ = INT64_MAX;  ///< a lookahead trial stops at this many total splits (see simulate())
    /// True inside a bounded lookahead trial that has reached its bound (drain and check_nodes stop).
    bool past_bound() const { return simulating_ && primary_splits() >= sim_stop_; }
    /// The count the lookahead minimises first: the domain splits with a domain, else all splits.
    std::int64_t primary_splits() const { return domain.empty() ? total_splits() : domain_splits; }
    struct Undo {
        enum What : std::int8_t { cell, region, region_cell };
        GridKey m;
        std::int8_t level;
        What what;
        std::int32_t old;  ///< previous state / region id (region_cell: the region whose cell list grew)
    };
    std::vector<Undo> undo_;
};

}  // namespace detail
HEXGEN_NAMESPACE_END
