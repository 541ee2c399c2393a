# Command-line tests of hexgen-mesh and hexgen-inspect: exit codes, located error messages, and no output
# file when meshing fails (run by cli_test.cmake, one ctest case for all, a few seconds on a coarse mesh).
if(TARGET hexgen-mesh AND TARGET hexgen-inspect)
  add_test(NAME cli COMMAND ${CMAKE_COMMAND}
    -DHEXGEN_MESH=$<TARGET_FILE:hexgen-mesh> -DHEXGEN_INSPECT=$<TARGET_FILE:hexgen-inspect>
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/tmp_cli -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.cmake)
  set_tests_properties(cli PROPERTIES TIMEOUT 300)
endif()
