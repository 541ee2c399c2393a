#include <doctest/doctest.h>

#include <hexgen/core/parallel.hpp>

#include <atomic>
#include <vector>

using namespace hexgen;

TEST_CASE("SpinBarrier: no thread passes a phase before all have arrived, over many phases") {
    constexpr int team = 3, phases = 2000;
    SpinBarrier sync(team);
    std::vector<std::atomic<int>> arrived(phases);
    std::atomic<int> early{0};
    parallel_blocks(team, team, [&](std::size_t, std::size_t, int) {
        for (int p = 0; p < phases; ++p) {
            arrived[p].fetch_add(1);
            sync.wait();
            if (arrived[p].load() != team) early.fetch_add(1);  // someone passed before the last arrived
        }
    }, 1);
    CHECK(early.load() == 0);
    for (int p = 0; p < phases; ++p) CHECK(arrived[p].load() == team);
}
