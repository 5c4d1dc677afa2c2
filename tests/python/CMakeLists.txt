# pytest through ctest (issue 23): the module from the build tree, the CLI
# beside it for the comparisons, the source tree as working directory (cases/).
execute_process(COMMAND ${Python3_EXECUTABLE} -c "import numpy, pytest" RESULT_VARIABLE qcd_python_test_deps
                OUTPUT_QUIET ERROR_QUIET)
if(NOT qcd_python_test_deps EQUAL 0)
  message(STATUS "qcd: the Python tests are not registered (${Python3_EXECUTABLE} lacks numpy or pytest; "
                 "scripts/setup installs python3-numpy and python3-pytest)")
  return()
endif()
add_test(NAME python.qcd
         COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/test_qcd.py
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(python.qcd PROPERTIES LABELS python COST 1000
                     ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;QCD_BIN=$<TARGET_FILE:qcd>;QCD_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")
# The notebook-style example of docs/ (docs/python.md), so that it stays in step.
add_test(NAME python.example COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/docs/python_example.py
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(python.example PROPERTIES LABELS python COST 500
                     ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;MPLBACKEND=Agg;PYTHONDONTWRITEBYTECODE=1")
# `pip install .` into a fresh venv (--system-site-packages, --no-build-isolation,
# offline), then docs/python_example.py from the installed package (issue 35).
# It packages the module built in this tree (QCD_BUILD_DIR, QCD_SKIP_BUILD):
# the packaging is tested, not a second compile. Label pip (ctest -L pip).
execute_process(COMMAND /usr/bin/python3 -c "import venv, ensurepip, setuptools, wheel" RESULT_VARIABLE qcd_pip_deps
                OUTPUT_QUIET ERROR_QUIET)
if(qcd_pip_deps EQUAL 0)
  add_test(NAME python.pip_install
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/pip_install.py ${PROJECT_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/pip_install ${PROJECT_BINARY_DIR})
  set_tests_properties(python.pip_install PROPERTIES LABELS "python;pip" COST 500 TIMEOUT 900)
else()
  message(STATUS "qcd: python.pip_install is not registered (/usr/bin/python3 lacks venv, ensurepip, setuptools or "
                 "wheel; scripts/setup installs python3-venv, python3-setuptools, python3-wheel)")
endif()
