find_package(GTest REQUIRED)
include(GoogleTest)

# qcd_add_test(name LABEL label SOURCES a.cpp ... LIBS qcd::core ...)
# One GoogleTest executable; its tests are registered with ctest under the
# library's label (core, design, verify, app).
function(qcd_add_test name)
  cmake_parse_arguments(ARG "" "LABEL" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE QCD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             QCD_BINARY_DIR="${PROJECT_BINARY_DIR}")
  qcd_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST PROPERTIES LABELS ${ARG_LABEL})
endfunction()

add_subdirectory(core)
add_subdirectory(app)
add_subdirectory(install)
add_subdirectory(design)
add_subdirectory(verify)
add_subdirectory(loop)
