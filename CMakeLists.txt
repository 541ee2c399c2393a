cmake_minimum_required(VERSION 3.21)
project(hexgen VERSION 0.1.0 DESCRIPTION "Adaptive all-hexahedral meshing by 2-refinement" LANGUAGES CXX)

include(GNUInstallDirs)
set(HEXGEN_IS_TOP_LEVEL ${PROJECT_IS_TOP_LEVEL})
option(HEXGEN_BUILD_TESTS "Build the doctest suites" ${HEXGEN_IS_TOP_LEVEL})
option(HEXGEN_BUILD_EXAMPLES "Build hexgen-mesh, hexgen-inspect and the examples" ${HEXGEN_IS_TOP_LEVEL})
option(HEXGEN_BUILD_BENCH "Build the Google Benchmark programs" ${HEXGEN_IS_TOP_LEVEL})
option(HEXGEN_FUZZ "Build libFuzzer targets for the readers (clang only)" OFF)
set(HEXGEN_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Folder of the public test surfaces (tests skip when absent)")

# Eigen: newer Eigen (5.x) version files reject a bare "3.4", while Eigen 3.4's own
# SameMajorVersion file rejects any range reaching past 4; ask for the range first, then 3.4.
find_package(Eigen3 3.4...<6 QUIET NO_MODULE)
if(NOT Eigen3_FOUND)
  find_package(Eigen3 3.4 REQUIRED NO_MODULE)
endif()
find_package(nanoflann REQUIRED)
find_package(Threads REQUIRED)

# --- the library: header only -------------------------------------------------------------------
add_library(hexgen INTERFACE)
add_library(hexgen::hexgen ALIAS hexgen)
target_include_directories(hexgen INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(hexgen INTERFACE cxx_std_20)
target_link_libraries(hexgen INTERFACE Eigen3::Eigen nanoflann::nanoflann Threads::Threads)

# --- install and package config -----------------------------------------------------------------
include(CMakePackageConfigHelpers)
install(TARGETS hexgen EXPORT hexgenTargets)
install(DIRECTORY include/hexgen DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT hexgenTargets NAMESPACE hexgen:: DESTINATION ${CMAKE_INSTALL_DATADIR}/cmake/hexgen)
configure_package_config_file(cmake/hexgenConfig.cmake.in ${PROJECT_BINARY_DIR}/hexgenConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_DATADIR}/cmake/hexgen)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/hexgenConfigVersion.cmake
  COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES ${PROJECT_BINARY_DIR}/hexgenConfig.cmake ${PROJECT_BINARY_DIR}/hexgenConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_DATADIR}/cmake/hexgen)

include(cmake/hexgenWarnings.cmake)

if(HEXGEN_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(HEXGEN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(HEXGEN_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  else()
    message(STATUS "hexgen: Google Benchmark not found, bench/ skipped")
  endif()
endif()
if(HEXGEN_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
