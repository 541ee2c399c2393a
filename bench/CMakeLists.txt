# Every bench/*.cpp is one Google Benchmark program, bench_<name>. Run them from the build folder:
#   ./bench/bench_io --benchmark_counters_tabular=true
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${bench_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(bench_${name} ${src})
  hexgen_project_options(bench_${name})
  target_link_libraries(bench_${name} PRIVATE benchmark::benchmark_main)
  target_compile_definitions(bench_${name} PRIVATE HEXGEN_DATA_DIR="${HEXGEN_DATA_DIR}")
endforeach()
