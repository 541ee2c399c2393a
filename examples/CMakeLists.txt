# Every examples/*.cpp is one program named after its file. The hexgen-* tools are installed.
file(GLOB example_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${example_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  hexgen_project_options(${name})
  target_compile_definitions(${name} PRIVATE HEXGEN_DATA_DIR="${HEXGEN_DATA_DIR}")
  if(name MATCHES "^hexgen-")
    install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endforeach()

# `cmake --build --preset demo` (and the demo workflow) runs the main job on a built-in input.
set(HEXGEN_DEMO_DIR ${PROJECT_BINARY_DIR}/demo)
if(TARGET hexgen-mesh)
  add_custom_target(demo
    COMMAND ${CMAKE_COMMAND} -E make_directory ${HEXGEN_DEMO_DIR}
    COMMAND $<TARGET_FILE:hexgen-mesh> -o ${HEXGEN_DEMO_DIR}/demo.vtu --report ${HEXGEN_DEMO_DIR}/demo.json
            --picture ${HEXGEN_DEMO_DIR}/demo.svg
    COMMAND ${CMAKE_COMMAND} -E echo "demo: mesh ${HEXGEN_DEMO_DIR}/demo.vtu, report ${HEXGEN_DEMO_DIR}/demo.json, picture ${HEXGEN_DEMO_DIR}/demo.svg"
    DEPENDS hexgen-mesh
    USES_TERMINAL)
elseif(TARGET hexgen-inspect)
  add_custom_target(demo
    COMMAND ${CMAKE_COMMAND} -E make_directory ${HEXGEN_DEMO_DIR}
    COMMAND $<TARGET_FILE:hexgen-inspect> --demo-surface ${HEXGEN_DEMO_DIR}/demo-surface.off
    COMMAND $<TARGET_FILE:hexgen-inspect> ${HEXGEN_DEMO_DIR}/demo-surface.off
    DEPENDS hexgen-inspect
    USES_TERMINAL)
endif()
