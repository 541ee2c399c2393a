# hexgen_project_options(target): warnings and settings for hexgen's own executables
# (tests, examples, benchmarks). Not applied to the installed INTERFACE target.
function(hexgen_project_options target)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -Wall -Wextra -Wno-unused-parameter)
  endif()
  target_link_libraries(${target} PRIVATE hexgen::hexgen)
endfunction()
