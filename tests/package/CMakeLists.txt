# Packaging tests: a consumer project built against the installed package (find_package), and one
# that pulls hexgen in with add_subdirectory. Both are configured, built and run by ctest.
add_test(NAME package_find_package
  COMMAND ${CMAKE_COMMAND}
    -DHEXGEN_BINARY_DIR=${PROJECT_BINARY_DIR}
    -DCONSUMER_SOURCE=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DWORK=${CMAKE_CURRENT_BINARY_DIR}/find_package
    -DMODE=install
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
add_test(NAME package_add_subdirectory
  COMMAND ${CMAKE_COMMAND}
    -DHEXGEN_SOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DCONSUMER_SOURCE=${CMAKE_CURRENT_SOURCE_DIR}/subdir
    -DWORK=${CMAKE_CURRENT_BINARY_DIR}/add_subdirectory
    -DMODE=subdir
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
# COST: ctest -j2 starts them right after the long suites (each compiles hexgen.hpp: about 30 CPU-s).
set_tests_properties(package_find_package package_add_subdirectory PROPERTIES TIMEOUT 600 COST 30)
