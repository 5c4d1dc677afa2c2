# Every shell and YAML example of README.md and docs/*.md runs as written
# (issue 35): tests/docs/run_doc_examples.py, from the source tree, against
# the qcd built here. Label docs (ctest -L docs).
if(NOT Python3_EXECUTABLE)
  find_package(Python3 COMPONENTS Interpreter QUIET)
endif()
execute_process(COMMAND ${Python3_EXECUTABLE} -c "import yaml" RESULT_VARIABLE qcd_docs_yaml OUTPUT_QUIET ERROR_QUIET)
if(NOT Python3_EXECUTABLE OR NOT qcd_docs_yaml EQUAL 0)
  message(STATUS "qcd: docs.examples is not registered (needs python3 with yaml: scripts/setup installs python3-yaml)")
  return()
endif()
add_test(NAME docs.examples
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/run_doc_examples.py ${PROJECT_SOURCE_DIR} $<TARGET_FILE:qcd>
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(docs.examples PROPERTIES LABELS docs COST 300 TIMEOUT 900 ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
