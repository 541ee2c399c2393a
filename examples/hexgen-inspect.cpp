// hexgen-inspect: report on a triangle surface or a hex mesh file (counts, topology, quality, validity).
// All the logic is in hexgen/pipeline/inspect.hpp (inspect_main), which the tests call directly.
//   hexgen-inspect FILE [--json] [--threads N]
//   hexgen-inspect --demo-surface OUT.off
// Exit status: 0 read (and valid, for a hex mesh), 1 unreadable file or invalid hex mesh, 2 usage error.
#include <hexgen/pipeline/inspect.hpp>

#include <iostream>

int main(int argc, char** argv) { return hexgen::inspect_main(argc, argv, std::cout, std::cerr); }
