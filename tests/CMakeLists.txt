# One doctest executable per pipeline stage (few executables keep the header-only build fast).
# Each suite is every tests/<area>/*.cpp plus the shared main; a precompiled header (tests/pch.hpp)
# carries doctest, Eigen and the standard library.
find_package(doctest REQUIRED)

# Optimisation of the test executables. The build of the tests is dominated by the compile time of
# the header-only library at -O3 (each TU optimises the stages it calls); -O1 keeps the hot paths fast
# enough for the tests and compiles the test sources in about 3/5 of the CPU time (test_smooth.cpp,
# same load: 47.5 CPU-s at -O3, 37.9 at -O2, 27.9 at -O1, 21.7 at -Og; -Og not taken: the run time of
# the tests at -Og was not measured). Added after the build type's flags
# (so NDEBUG and the rest of Release stay); examples, hexgen-mesh and bench keep the build type's -O3.
# Empty: the build type's flags unchanged.
set(HEXGEN_TEST_OPTIMIZE "-O1" CACHE STRING "Optimisation flags of the test executables (after the build type's flags)")
separate_arguments(hexgen_test_optimize UNIX_COMMAND "${HEXGEN_TEST_OPTIMIZE}")

add_library(hexgen_test_main OBJECT main.cpp pch.cpp)
target_link_libraries(hexgen_test_main PRIVATE doctest::doctest hexgen::hexgen)
target_precompile_headers(hexgen_test_main PRIVATE pch.hpp)
# The suites reuse this PCH: same optimisation flags, or GCC rejects it.
target_compile_options(hexgen_test_main PRIVATE ${hexgen_test_optimize})
# main.cpp defines DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN before including doctest: no PCH there.
set_source_files_properties(main.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)

find_program(HEXGEN_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(HEXGEN_GMSH gmsh)

function(hexgen_add_test_suite area)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*.cpp)
  if(NOT sources)
    return()
  endif()
  set(target hexgen_tests_${area})
  add_executable(${target} ${sources} $<TARGET_OBJECTS:hexgen_test_main>)
  hexgen_project_options(${target})
  target_compile_options(${target} PRIVATE ${hexgen_test_optimize})
  target_link_libraries(${target} PRIVATE doctest::doctest)
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_precompile_headers(${target} REUSE_FROM hexgen_test_main)
  target_compile_definitions(${target} PRIVATE
    HEXGEN_DATA_DIR="${HEXGEN_DATA_DIR}"
    HEXGEN_PYTHON3="${HEXGEN_PYTHON3}"
    HEXGEN_GMSH="${HEXGEN_GMSH}"
    HEXGEN_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp_${area}"
    HEXGEN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp_${area})
  add_test(NAME ${area} COMMAND ${target})
  set_tests_properties(${area} PROPERTIES TIMEOUT 600)
endfunction()

# The build starts the suites in this order: pipeline (one long TU) first, so it does not end the build
# alone on one core.
foreach(area pipeline core io quality geometry tree conform boundary features)
  hexgen_add_test_suite(${area})
endforeach()
# ctest -j2 starts the tests in decreasing COST (a clean clone has no timings of an earlier run):
# the longest suites first, so no long suite starts last on an idle second core. Costs: CPU seconds of
# each suite, measured 2026-12-22 on the -O3 build and rounded up (pipeline: 9.3 s at -O3, 14.8 s at
# -O1); the package tests cost about 30 (tests/package). Suites not listed (new areas) keep cost 0.
set(hexgen_test_costs conform 60 geometry 14 tree 14 pipeline 11 quality 7 io 5 features 2 boundary 2 core 1)
while(hexgen_test_costs)
  list(POP_FRONT hexgen_test_costs area cost)
  if(TEST ${area})
    set_tests_properties(${area} PROPERTIES COST ${cost})
  endif()
endwhile()

add_subdirectory(cli)
add_subdirectory(package)
