# The `qcd` Python module (issue 23): python/qcd/__init__.py around the
# compiled qcd._qcd (pybind11). Built into ${CMAKE_BINARY_DIR}/python/qcd, so
# that PYTHONPATH=${CMAKE_BINARY_DIR}/python imports it from the build tree.
pybind11_add_module(qcd_python MODULE NO_EXTRAS qcd_module.cpp)
set_target_properties(qcd_python PROPERTIES OUTPUT_NAME _qcd
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/qcd)
target_link_libraries(qcd_python PRIVATE qcd::app)
target_compile_definitions(qcd_python PRIVATE QCD_VERSION="${PROJECT_VERSION}")  # qcd.__version__
qcd_warnings(qcd_python)
configure_file(qcd/__init__.py ${CMAKE_BINARY_DIR}/python/qcd/__init__.py COPYONLY)
# Where the seed's scenarios are when qcd.reproduce is not run from the source tree.
file(WRITE ${CMAKE_BINARY_DIR}/python/qcd/_build.py "SOURCE_DIR = \"${PROJECT_SOURCE_DIR}\"\n")

# Where the interpreter looks under an install prefix: on Debian
# lib/python3.11/dist-packages (its default scheme posix_local puts local
# installs in /usr/local/lib/python3.X/dist-packages, which is on
# /usr/bin/python3's sys.path; lib/python3/dist-packages is not, it is
# Debian's own packages' under /usr), elsewhere lib/python3.X/site-packages.
execute_process(COMMAND ${Python3_EXECUTABLE} -c
  "import sysconfig; s = sysconfig.get_default_scheme(); p = sysconfig.get_path('platlib', s, vars={'base': '/P', 'platbase': '/P'}); print(p.replace('/P/local/' if s == 'posix_local' else '/P/', '', 1))"
  OUTPUT_VARIABLE qcd_python_site OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE qcd_python_site_rc)
if(NOT qcd_python_site_rc EQUAL 0 OR qcd_python_site STREQUAL "")
  set(qcd_python_site "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages")
endif()
set(QCD_PYTHON_INSTALL_DIR "${qcd_python_site}" CACHE STRING
    "where `cmake --install` puts the qcd Python package, relative to the prefix (the interpreter's site directory)")
if(QCD_PYTHON_INSTALL_DIR STREQUAL "lib/python3/dist-packages")
  # The earlier default, on no sys.path under /usr/local: replaced.
  set(QCD_PYTHON_INSTALL_DIR "${qcd_python_site}" CACHE STRING
      "where `cmake --install` puts the qcd Python package, relative to the prefix (the interpreter's site directory)" FORCE)
endif()
install(TARGETS qcd_python LIBRARY DESTINATION ${QCD_PYTHON_INSTALL_DIR}/qcd)
install(FILES qcd/__init__.py ${CMAKE_BINARY_DIR}/python/qcd/_build.py DESTINATION ${QCD_PYTHON_INSTALL_DIR}/qcd)
