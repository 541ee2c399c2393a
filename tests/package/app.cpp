// A host program using the hexgen package (installed, or added with add_subdirectory): builds a tiny hex
// mesh, writes and reads it back, and reads a surface it wrote itself. argv[1]: a scratch path prefix.
#include <hexgen/hexgen.hpp>

#include <cstdio>
#include <string>

int main(int argc, char** argv) {
    if (argc < 2) return 2;
    const std::string prefix = argv[1];
    try {
        hexgen::HexMesh m;
        for (int k = 0; k < 2; ++k)
            for (int j = 0; j < 2; ++j)
                for (int i = 0; i < 2; ++i) m.points.emplace_back(i, j, k);
        m.hexes.push_back({0, 1, 3, 2, 4, 5, 7, 6});
        hexgen::compute_boundary(m);
        hexgen::write_mesh(m, prefix + ".vtu");
        hexgen::HexMesh back = hexgen::read_mesh(prefix + ".vtu");
        if (back.num_hexes() != 1 || !hexgen::is_conforming(back)) return 1;

        hexgen::SurfaceMesh s;
        s.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
        s.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
        hexgen::write_surface(s, prefix + ".off");
        hexgen::SurfaceMesh t = hexgen::read_surface(prefix + ".off");
        if (t.num_triangles() != 4) return 1;
        std::printf("hexgen %s: %d hex read back, %d triangles read back\n", HEXGEN_VERSION_STRING, back.num_hexes(),
                    t.num_triangles());
    } catch (const hexgen::Error& e) {
        std::fprintf(stderr, "app: %s\n", e.what());
        return 1;
    }
    return 0;
}
