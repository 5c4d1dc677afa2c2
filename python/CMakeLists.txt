# The `qcd` Python module (issue 23): python/qcd/__init__.py around the
# compiled qcd._qcd (pybind11). Built into ${CMAKE_BINARY_DIR}/python/qcd, so
# that PYTHONPATH=${CMAKE_BINARY_DIR}/python imports it from the build tree.
pybind11_add_module(qcd_python MODULE NO_EXTRAS qcd_module.cpp)
set_target_properties(qcd_python PROPERTIES OUTPUT_NAME _qcd
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/qcd)
target_link_libraries(qcd_python PRIVATE qcd::app)
qcd_warnings(qcd_python)
configure_file(qcd/__init__.py ${CMAKE_BINARY_DIR}/python/qcd/__init__.py COPYONLY)
# Where the seed's scenarios are when qcd.reproduce is not run from the source tree.
file(WRITE ${CMAKE_BINARY_DIR}/python/qcd/_build.py "SOURCE_DIR = \"${PROJECT_SOURCE_DIR}\"\n")

set(QCD_PYTHON_INSTALL_DIR "lib/python3/dist-packages" CACHE STRING
    "where `make install` puts the qcd Python package, relative to the prefix (Debian's dist-packages)")
install(TARGETS qcd_python LIBRARY DESTINATION ${QCD_PYTHON_INSTALL_DIR}/qcd)
install(FILES qcd/__init__.py ${CMAKE_BINARY_DIR}/python/qcd/_build.py DESTINATION ${QCD_PYTHON_INSTALL_DIR}/qcd)
