// A host program using the installed hexgen package: builds a tiny hex mesh, writes it, reads it back.
#include <hexgen/hexgen.hpp>

#include <cstdio>

int main(int argc, char** argv) {
    if (argc < 2) return 2;
    hexgen::HexMesh m;
    for (int k = 0; k < 2; ++k)
        for (int j = 0; j < 2; ++j)
            for (int i = 0; i < 2; ++i) m.points.emplace_back(i, j, k);
    m.hexes.push_back({0, 1, 3, 2, 4, 5, 7, 6});
    hexgen::compute_boundary(m);
    if (m.boundary.size() != 6) return 1;
    std::printf("hexgen %s: %d hexes, %zu boundary quads\n", HEXGEN_VERSION_STRING, m.num_hexes(), m.boundary.size());
    return 0;
}
