// libFuzzer target: the OBJ surface reader (see fuzz_surface.hpp).
#include "fuzz_surface.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    return hexgen_fuzz_surface(data, size, "obj");
}
