# Installs the build tree into a scratch prefix, configures and builds a
# consumer with find_package(qcd), runs it and checks its output.
file(REMOVE_RECURSE ${WORK_DIR})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${QCD_BINARY_DIR} --prefix ${WORK_DIR}/prefix
  RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install failed: ${rc}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -S ${CONSUMER_SOURCE_DIR} -B ${WORK_DIR}/build
  -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix -DCMAKE_BUILD_TYPE=Release RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "configuring the consumer failed: ${rc}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK_DIR}/build RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "building the consumer failed: ${rc}")
endif()
execute_process(COMMAND ${WORK_DIR}/build/consumer OUTPUT_VARIABLE out RESULT_VARIABLE rc)
string(STRIP "${out}" out)
if(NOT rc EQUAL 0 OR NOT out STREQUAL "10.976000")
  message(FATAL_ERROR "consumer printed '${out}' (exit ${rc}), expected 10.976000 = 1.12 * 9.8")
endif()
message(STATUS "consumer linked qcd::core and printed ${out}")

# The Python package (issue 23), when it was built: imported from the
# install tree alone, computing the closed-form rise time τ·ln 9 of a
# first-order step response.
if(PYTHON)
  set(site ${WORK_DIR}/prefix/${PYTHON_INSTALL_DIR})
  execute_process(COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${site} PYTHONDONTWRITEBYTECODE=1 ${PYTHON} -c
    "import math, numpy as np, qcd; assert qcd.__file__.startswith('${site}'), qcd.__file__; t = np.arange(0, 5, 1e-4); m = qcd.metrics(t, np.ones_like(t), 1 - np.exp(-t / 0.5), kind='step'); assert abs(m['rise_time'] - 0.5 * math.log(9)) < 2e-4, m; print('%.4f' % m['rise_time'])"
    OUTPUT_VARIABLE out ERROR_VARIABLE err RESULT_VARIABLE rc)
  string(STRIP "${out}" out)
  if(NOT rc EQUAL 0 OR NOT out STREQUAL "1.0986")
    message(FATAL_ERROR "the installed Python package printed '${out}' (exit ${rc}), expected 1.0986 = 0.5 ln 9: ${err}")
  endif()
  message(STATUS "the installed qcd Python package computed the rise time ${out} s")
  # Installed under /usr/local, the package is where that interpreter looks
  # without PYTHONPATH (Debian: /usr/local/lib/python3.X/dist-packages).
  execute_process(COMMAND ${CMAKE_COMMAND} -E env --unset=PYTHONPATH ${PYTHON} -c
    "import sys; assert '/usr/local/${PYTHON_INSTALL_DIR}' in sys.path, sys.path"
    ERROR_VARIABLE err RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "/usr/local/${PYTHON_INSTALL_DIR} is not on ${PYTHON}'s sys.path: ${err}")
  endif()
endif()
