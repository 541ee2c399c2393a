// Minimal surface loader for the geometry tests and benchmark (OFF, OBJ, binary/ASCII STL, PLY ascii /
// binary little endian). It only has to read the public test set; the real readers live in io/.
// STL is welded by exact coordinates. Polygons are fan-triangulated.
#pragma once
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "hexgen/core/surface_mesh.hpp"

namespace hexgen_test {

inline void add_polygon(hexgen::SurfaceMesh& m, const std::vector<hexgen::Index>& poly) {
    for (std::size_t k = 1; k + 1 < poly.size(); ++k) {
        m.triangles.push_back({poly[0], poly[k], poly[k + 1]});
        m.source_polygon.push_back(static_cast<hexgen::Index>(m.source_polygon.size()));
    }
}

inline std::vector<std::string> off_tokens(std::istream& in) {
    std::vector<std::string> tok;
    std::string line;
    while (std::getline(in, line)) {
        const auto h = line.find('#');
        if (h != std::string::npos) line.resize(h);
        std::istringstream s(line);
        std::string t;
        while (s >> t) tok.push_back(t);
    }
    return tok;
}

inline hexgen::SurfaceMesh load_model(const std::string& path) {
    hexgen::SurfaceMesh m;
    const std::string ext = path.substr(path.rfind('.') + 1);
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error("cannot open " + path);
    if (ext == "off") {
        const auto tok = off_tokens(in);
        std::size_t i = 0;
        if (tok[i].find("OFF") != std::string::npos) ++i;
        const long nv = std::stol(tok[i++]), nf = std::stol(tok[i++]);
        ++i;
        for (long v = 0; v < nv; ++v, i += 3)
            m.points.emplace_back(std::stod(tok[i]), std::stod(tok[i + 1]), std::stod(tok[i + 2]));
        for (long f = 0; f < nf; ++f) {
            const long k = std::stol(tok[i++]);
            std::vector<hexgen::Index> poly;
            for (long j = 0; j < k; ++j) poly.push_back(std::stoi(tok[i++]));
            add_polygon(m, poly);
        }
    } else if (ext == "obj") {
        std::string line;
        while (std::getline(in, line)) {
            std::istringstream s(line);
            std::string t;
            s >> t;
            if (t == "v") {
                double x, y, z;
                s >> x >> y >> z;
                m.points.emplace_back(x, y, z);
            } else if (t == "f") {
                std::vector<hexgen::Index> poly;
                std::string w;
                while (s >> w) {
                    long idx = std::stol(w.substr(0, w.find('/')));
                    poly.push_back(static_cast<hexgen::Index>(idx < 0 ? static_cast<long>(m.points.size()) + idx : idx - 1));
                }
                add_polygon(m, poly);
            }
        }
    } else if (ext == "stl") {
        std::vector<char> buf((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        std::map<std::array<double, 3>, hexgen::Index> weld;
        auto vertex = [&](double x, double y, double z) {
            auto [it, fresh] = weld.emplace(std::array<double, 3>{x, y, z}, static_cast<hexgen::Index>(m.points.size()));
            if (fresh) m.points.emplace_back(x, y, z);
            return it->second;
        };
        std::uint32_t n = 0;
        if (buf.size() >= 84) std::memcpy(&n, buf.data() + 80, 4);
        if (buf.size() == 84 + 50ull * n) {
            for (std::uint32_t f = 0; f < n; ++f) {
                const char* r = buf.data() + 84 + 50ull * f + 12;
                std::vector<hexgen::Index> poly;
                for (int k = 0; k < 3; ++k) {
                    float c[3];
                    std::memcpy(c, r + 12 * k, 12);
                    poly.push_back(vertex(c[0], c[1], c[2]));
                }
                add_polygon(m, poly);
            }
        } else {
            std::istringstream s(std::string(buf.begin(), buf.end()));
            std::string t;
            std::vector<hexgen::Index> poly;
            while (s >> t) {
                if (t == "vertex") {
                    double x, y, z;
                    s >> x >> y >> z;
                    poly.push_back(vertex(x, y, z));
                    if (poly.size() == 3) {
                        add_polygon(m, poly);
                        poly.clear();
                    }
                }
            }
        }
    } else if (ext == "ply") {
        std::string line;
        bool binary = false;
        long nv = 0, nf = 0;
        std::string element;
        std::vector<std::string> vprops;  // types of vertex properties
        std::string count_type = "uchar", index_type = "int";
        while (std::getline(in, line)) {
            std::istringstream s(line);
            std::string t;
            s >> t;
            if (t == "format") {
                std::string f;
                s >> f;
                binary = f == "binary_little_endian";
            } else if (t == "element") {
                s >> element;
                (element == "vertex" ? nv : nf) = [&] { long c; s >> c; return c; }();
            } else if (t == "property") {
                std::string ty;
                s >> ty;
                if (element == "vertex") vprops.push_back(ty);
                if (element == "face" && ty == "list") s >> count_type >> index_type;
            } else if (t == "end_header") {
                break;
            }
        }
        auto size_of = [](const std::string& ty) {
            if (ty == "char" || ty == "uchar" || ty == "int8" || ty == "uint8") return 1;
            if (ty == "short" || ty == "ushort" || ty == "int16" || ty == "uint16") return 2;
            if (ty == "double" || ty == "float64") return 8;
            return 4;
        };
        auto read_bin = [&](const std::string& ty) -> double {
            char b[8];
            in.read(b, size_of(ty));
            if (ty == "float" || ty == "float32") { float f; std::memcpy(&f, b, 4); return f; }
            if (ty == "double" || ty == "float64") { double d; std::memcpy(&d, b, 8); return d; }
            if (ty == "uchar" || ty == "uint8") return static_cast<unsigned char>(b[0]);
            if (ty == "char" || ty == "int8") return static_cast<signed char>(b[0]);
            if (ty == "int" || ty == "int32") { std::int32_t i; std::memcpy(&i, b, 4); return i; }
            if (ty == "uint" || ty == "uint32") { std::uint32_t i; std::memcpy(&i, b, 4); return i; }
            if (ty == "short" || ty == "int16") { std::int16_t i; std::memcpy(&i, b, 2); return i; }
            std::uint16_t i; std::memcpy(&i, b, 2); return i;
        };
        for (long v = 0; v < nv; ++v) {
            double c[3] = {0, 0, 0};
            for (std::size_t k = 0; k < vprops.size(); ++k) {
                double x;
                if (binary) x = read_bin(vprops[k]); else in >> x;
                if (k < 3) c[k] = x;
            }
            m.points.emplace_back(c[0], c[1], c[2]);
        }
        for (long f = 0; f < nf; ++f) {
            long k;
            if (binary) k = static_cast<long>(read_bin(count_type)); else in >> k;
            std::vector<hexgen::Index> poly;
            for (long j = 0; j < k; ++j) {
                long idx;
                if (binary) idx = static_cast<long>(read_bin(index_type)); else in >> idx;
                poly.push_back(static_cast<hexgen::Index>(idx));
            }
            add_polygon(m, poly);
        }
    } else {
        throw std::runtime_error("unknown extension " + path);
    }
    return m;
}

}  // namespace hexgen_test
