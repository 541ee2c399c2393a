// hexgen/features/feature_file.hpp
// Feature files: a user's list of feature edges (and corners) for a surface.
//
// Format (text): one feature edge per line as two 0-based surface vertex ids "i j"; "corner i" marks vertex i
// as a corner; '#' starts a comment; blank lines are ignored.
//   FeatureSet read_feature_file(path, const SurfaceMesh&, const FeatureOptions& = {})
//     Reads the file and builds the FeatureSet with build_feature_set() (curves, corners, patches; the
//     options' turn angle may add corners). Unreadable file, malformed line, or an index outside the surface
//     -> hexgen::Error with file:line.
//   void write_feature_file(path, const FeatureSet&)   writes every curve edge and every corner; reading the
//     file back with the same options gives the same FeatureSet. Unwritable file -> hexgen::Error.
#pragma once
#include <cctype>
#include <fstream>
#include <sstream>
#include <string>

#include "feature_set.hpp"

HEXGEN_NAMESPACE_BEGIN

inline FeatureSet read_feature_file(const std::string& path, const SurfaceMesh& surface, const FeatureOptions& opt = {}) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error("cannot open feature file", ErrorLocation{path});
    std::vector<std::array<Index, 2>> edges;
    std::vector<Index> corners;
    std::string line;
    std::int64_t ln = 0;
    const long long n = surface.num_points();
    auto parse_index = [&](const std::string& tok) -> Index {
        std::size_t pos = 0;
        long long v = 0;
        bool ok = !tok.empty() && (std::isdigit(static_cast<unsigned char>(tok[0])) || tok[0] == '-');
        if (ok) {
            try { v = std::stoll(tok, &pos); } catch (...) { ok = false; }
        }
        if (!ok || pos != tok.size())
            throw Error("malformed feature line: '" + tok + "' is not a vertex index", ErrorLocation{path, ln});
        if (v < 0 || v >= n)
            throw Error("vertex index " + tok + " is out of range (the surface has " + std::to_string(n) + " vertices)",
                        ErrorLocation{path, ln});
        return static_cast<Index>(v);
    };
    while (std::getline(in, line)) {
        ++ln;
        const std::size_t hash = line.find('#');
        if (hash != std::string::npos) line.resize(hash);
        std::istringstream ls(line);
        std::vector<std::string> tok;
        for (std::string t; ls >> t;) tok.push_back(t);
        if (tok.empty()) continue;
        if (tok[0] == "corner") {
            if (tok.size() != 2) throw Error("malformed feature line: expected 'corner i'", ErrorLocation{path, ln});
            corners.push_back(parse_index(tok[1]));
        } else {
            if (tok.size() != 2) throw Error("malformed feature line: expected two vertex indices 'i j'", ErrorLocation{path, ln});
            const Index a = parse_index(tok[0]), b = parse_index(tok[1]);
            if (a == b) throw Error("malformed feature line: an edge needs two different vertices", ErrorLocation{path, ln});
            edges.push_back({a, b});
        }
    }
    if (in.bad()) throw Error("read error in feature file", ErrorLocation{path, ln});
    return build_feature_set(surface, edges, corners, opt);
}

inline void write_feature_file(const std::string& path, const FeatureSet& fs) {
    std::ofstream out(path, std::ios::binary);
    if (!out) throw Error("cannot write feature file", ErrorLocation{path});
    out << "# hexgen feature file: one edge per line (0-based surface vertex ids), 'corner i' for corners\n";
    for (const Index c : fs.corners) out << "corner " << c << '\n';
    for (const auto& e : fs.edges()) out << e[0] << ' ' << e[1] << '\n';
    if (!out) throw Error("write error in feature file", ErrorLocation{path});
}

HEXGEN_NAMESPACE_END
