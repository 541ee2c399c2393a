# Configures, builds and runs a consumer project (called by ctest, see CMakeLists.txt).
# The consumer is built without a build type (no optimisation): it checks that the package configures,
# compiles, links and runs, on one hex and four triangles; at Release (-O3) compiling app.cpp with
# the whole of hexgen.hpp cost 45 CPU-s per consumer, without optimisation 27 (-O1: 30).
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})
function(step)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "step failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
endfunction()
if(MODE STREQUAL "install")
  step(${CMAKE_COMMAND} --install ${HEXGEN_BINARY_DIR} --prefix ${WORK}/prefix)
  step(${CMAKE_COMMAND} -S ${CONSUMER_SOURCE} -B ${WORK}/build -DCMAKE_BUILD_TYPE=
       -DCMAKE_PREFIX_PATH=${WORK}/prefix)
else()
  step(${CMAKE_COMMAND} -S ${CONSUMER_SOURCE} -B ${WORK}/build -DCMAKE_BUILD_TYPE=
       -DHEXGEN_SOURCE_DIR=${HEXGEN_SOURCE_DIR})
endif()
step(${CMAKE_COMMAND} --build ${WORK}/build)
step(${WORK}/build/app ${WORK}/out)
message(STATUS "consumer ran")
