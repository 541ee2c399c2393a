// The packed key maps of the conform stage's hot loops (detail::GridCellMap over U64KeyMap, and its wide
// fallback) against std::map on random keys: same answers, keys outside the box answer empty.
#include <doctest/doctest.h>

#include <map>
#include <random>

#include <hexgen/conform/detail/key_map.hpp>

using namespace hexgen;

TEST_CASE("key maps: packed and wide grid-cell maps agree with std::map") {
    std::mt19937_64 rng(7);
    for (const std::int64_t span : {std::int64_t{1000}, std::int64_t{1} << 40}) {  // packed, then wide (3 * 41 + 5 > 63)
        const std::array<std::int64_t, 3> lo{-span / 2, 3, -7}, hi{span / 2, 3 + span, -7 + span};
        detail::GridCellMap<-5> map(lo, hi, 64);
        CHECK(map.packed() == (span == 1000));
        std::map<std::array<std::int64_t, 4>, Index> ref;
        std::uniform_int_distribution<std::int64_t> u(0, span);
        for (int i = 0; i < 20000; ++i) {
            const std::array<std::int64_t, 3> k{lo[0] + u(rng), lo[1] + u(rng), lo[2] + u(rng)};
            const int level = static_cast<int>(rng() % 22);
            const Index v = static_cast<Index>(rng() % 1000);
            if (rng() % 2) {
                const Index got = map.insert(k, level, v);
                auto it = ref.emplace(std::array<std::int64_t, 4>{k[0], k[1], k[2], level}, v).first;
                CHECK(got == it->second);
            } else {
                const Index old = map.assign(k, level, v);
                auto it = ref.find({k[0], k[1], k[2], level});
                CHECK(old == (it == ref.end() ? -5 : it->second));
                ref[{k[0], k[1], k[2], level}] = v;
            }
        }
        CHECK(map.size() == ref.size());
        for (const auto& [k, v] : ref) REQUIRE(map.find({k[0], k[1], k[2]}, static_cast<int>(k[3])) == v);
        CHECK(map.find({lo[0] - 1, lo[1], lo[2]}, 0) == -5);
        CHECK(map.find({hi[0] + 1, lo[1], lo[2]}, 0) == -5);
        CHECK_THROWS_AS(map.insert({lo[0], hi[1] + 1, lo[2]}, 0, 1), Error);
    }
}
