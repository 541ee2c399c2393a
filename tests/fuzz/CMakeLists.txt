# libFuzzer targets for the surface readers (configure with the "fuzz" preset: clang++, HEXGEN_FUZZ=ON).
# Each fuzz_<fmt> feeds its input to read_surface_from_memory(bytes, "<fmt>") and, when that succeeds,
# checks the mesh invariants and runs diagnose_surface; hexgen::Error is the expected outcome for bad
# input, anything else (crash, sanitizer report, other exception, hang) is a finding. Run e.g.
#   ./build-fuzz/tests/fuzz/fuzz_obj -max_total_time=60 -rss_limit_mb=2048 -dict=tests/fuzz/dict/obj.dict \
#       <scratch corpus dir> tests/fuzz/corpus/obj
# Crashers go to tests/fuzz/regressions/ (replayed by tests/io/test_read_surface_fuzz_regressions.cpp).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "hexgen: HEXGEN_FUZZ needs clang++ (libFuzzer); fuzz targets skipped")
  return()
endif()
foreach(fmt obj stl off ply)
  add_executable(fuzz_${fmt} fuzz_${fmt}.cpp)
  target_link_libraries(fuzz_${fmt} PRIVATE hexgen::hexgen)
  target_compile_options(fuzz_${fmt} PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
                         -fno-omit-frame-pointer)
  target_link_options(fuzz_${fmt} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
