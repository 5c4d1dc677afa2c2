# find_package(qcd) from a tiny external project against the install tree.
add_test(NAME install_find_package
  COMMAND ${CMAKE_COMMAND}
    -DQCD_BINARY_DIR=${PROJECT_BINARY_DIR}
    -DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work
    "-DPYTHON=$<$<TARGET_EXISTS:qcd_python>:${Python3_EXECUTABLE}>"
    -DPYTHON_INSTALL_DIR=${QCD_PYTHON_INSTALL_DIR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_install_test.cmake)
set_tests_properties(install_find_package PROPERTIES LABELS core)
