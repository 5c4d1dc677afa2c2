find_package(GTest REQUIRED)
include(GoogleTest)

# qcd_add_test(name LABEL label [COST c] SOURCES a.cpp ... LIBS qcd::core ...)
# One GoogleTest executable; its tests are registered with ctest under the
# library's label (core, design, verify, app). COST (ctest's property): the
# long ones start first, so a fresh clone's `ctest -j` (no timing history
# yet) does not end with one core running a minute-long test alone.
function(qcd_add_test name)
  cmake_parse_arguments(ARG "" "LABEL;COST" "SOURCES;LIBS" ${ARGN})
  if(NOT ARG_COST)
    set(ARG_COST 0)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE QCD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             QCD_BINARY_DIR="${PROJECT_BINARY_DIR}")
  if(QCD_WITH_MPI)
    target_compile_definitions(${name} PRIVATE QCD_MPIEXEC="${MPIEXEC_EXECUTABLE}")
  endif()
  qcd_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST PROPERTIES LABELS ${ARG_LABEL} COST ${ARG_COST})
endfunction()

add_subdirectory(core)
add_subdirectory(app)
add_subdirectory(install)
add_subdirectory(design)
add_subdirectory(verify)
add_subdirectory(loop)
add_subdirectory(codegen)
if(TARGET qcd_python)
  add_subdirectory(python)
endif()
add_subdirectory(docs)
