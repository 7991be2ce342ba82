# Helpers that every module, test and tool uses, so the layout and the light/heavy split stay explicit.
#
#   auvkit_add_module(NAME KIND LIGHT|HEAVY SOURCES a.cpp ... [DEPS target ...] [PRIVATE_DEPS target ...])
#   auvkit_add_test(NAME SOURCES a.cpp ... DEPS target ...)
#   auvkit_add_tool(NAME SOURCES main.cpp DEPS target ...)
#
# A LIGHT module may depend only on light modules and light third-party libraries: the onboard binary
# (auv-runner) links only light modules, so Ceres, PCL, CGAL, VTK, GDAL, Embree and OMPL stay out of it.

set(AUVKIT_HEAVY_PATTERN "([Cc]eres|pcl|PCL|CGAL|VTK|vtk|GDAL|gdal|[Ee]mbree|ompl|OMPL)")

function(auvkit_add_module name)
  cmake_parse_arguments(M "" "KIND" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  if(NOT M_KIND MATCHES "^(LIGHT|HEAVY)$")
    message(FATAL_ERROR "auvkit module ${name}: KIND must be LIGHT or HEAVY")
  endif()
  if(M_KIND STREQUAL "LIGHT")
    foreach(dep IN LISTS M_DEPS M_PRIVATE_DEPS)
      if(dep MATCHES "${AUVKIT_HEAVY_PATTERN}")
        message(FATAL_ERROR "light module ${name} must not depend on heavy library ${dep}")
      endif()
      if(dep MATCHES "^auvkit::(.*)$")
        get_property(dep_kind GLOBAL PROPERTY AUVKIT_KIND_${CMAKE_MATCH_1})
        if(dep_kind STREQUAL "HEAVY")
          message(FATAL_ERROR "light module ${name} must not depend on heavy module ${dep}")
        endif()
      endif()
    endforeach()
  endif()
  add_library(auvkit_${name} STATIC ${M_SOURCES})
  add_library(auvkit::${name} ALIAS auvkit_${name})
  target_include_directories(auvkit_${name} PUBLIC ${PROJECT_SOURCE_DIR}/lib)
  target_link_libraries(auvkit_${name} PUBLIC ${M_DEPS} PRIVATE ${M_PRIVATE_DEPS})
  target_compile_options(auvkit_${name} PRIVATE -Wall -Wextra -Wpedantic)
  set_property(GLOBAL PROPERTY AUVKIT_KIND_${name} ${M_KIND})
  set_property(GLOBAL APPEND PROPERTY AUVKIT_${M_KIND}_MODULES auvkit::${name})
endfunction()

function(auvkit_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_DEPS} auvkit::testing GTest::gtest GTest::gtest_main)
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
    PROPERTIES ENVIRONMENT "AUVKIT_SHARED_DATA=${AUVKIT_SHARED_DATA_DIR};AUVKIT_BUILD_DIR=${PROJECT_BINARY_DIR};AUVKIT_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()

function(auvkit_add_tool name)
  cmake_parse_arguments(A "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  target_link_libraries(${name} PRIVATE ${A_DEPS})
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  set_property(GLOBAL APPEND PROPERTY AUVKIT_TOOLS ${name})
endfunction()

# auvkit_add_fuzzer(NAME SOURCES harness.cpp DEPS target ...)
# A libFuzzer binary (clang only; configure with -DAUVKIT_FUZZ=ON, see scripts/fuzz.sh). The harness also
# runs under ctest through a GoogleTest corpus test in the module, so every build exercises it.
function(auvkit_add_fuzzer name)
  cmake_parse_arguments(F "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${F_SOURCES})
  target_link_libraries(${name} PRIVATE ${F_DEPS})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
  set_property(GLOBAL APPEND PROPERTY AUVKIT_FUZZERS ${name})
endfunction()
