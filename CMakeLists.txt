cmake_minimum_required(VERSION 3.25)
project(qcd VERSION 0.1.0 DESCRIPTION "Design and certification of robust quadcopter flight controllers" LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

include(CTest)  # defines BUILD_TESTING (ON by default)
option(QCD_BUILD_BENCH "Build the Google Benchmark programs in bench/" ON)
option(QCD_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(QCD_BUILD_FUZZ "Build the libFuzzer targets in tests/fuzz (needs clang and libclang-rt-14-dev)" OFF)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(TBB REQUIRED)
# MPI (issue 20): `mpirun -np N qcd …` shares the independent items of a
# command between processes (core/distributed.hpp). Without it the same
# commands run in one process.
option(QCD_WITH_MPI "share work items between MPI ranks (Open MPI, Debian libopenmpi-dev)" ON)
if(QCD_WITH_MPI)
  set(MPI_CXX_SKIP_MPICXX ON)  # the C API only (the C++ bindings are deprecated)
  find_package(MPI REQUIRED COMPONENTS CXX)
endif()
# The Python module (issue 23, python/): built when Debian's python3-dev and
# pybind11-dev are there (scripts/setup installs them). Debian's interpreter
# first: its python3-numpy and python3-pytest are the ones the tests need,
# whatever other python3 comes first on PATH.
option(QCD_WITH_PYTHON "build the qcd Python module (pybind11)" ON)
if(QCD_WITH_PYTHON)
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 COMPONENTS Interpreter Development.Module)
  if(Python3_FOUND)
    set(PYBIND11_FINDPYTHON ON)
    find_package(pybind11 CONFIG)
  endif()
  if(NOT Python3_FOUND OR NOT pybind11_FOUND)
    message(STATUS "qcd: the Python module is not built (python3-dev or pybind11-dev missing; scripts/setup installs them)")
  endif()
endif()
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)

if(QCD_BUILD_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(QCD_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# Warnings for our own code only (dependencies come in as system headers).
function(qcd_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
endfunction()

include(GNUInstallDirs)

add_subdirectory(core)
add_subdirectory(verify)
add_subdirectory(design)
add_subdirectory(loop)
add_subdirectory(codegen)
add_subdirectory(reports)
add_subdirectory(app)
if(QCD_WITH_PYTHON AND Python3_FOUND AND pybind11_FOUND)
  add_subdirectory(python)
endif()

if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
if(QCD_BUILD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(QCD_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# Installation: libraries, headers, and a qcdConfig.cmake so that other
# projects can find_package(qcd) and link qcd::core.
install(TARGETS qcd_core EXPORT qcdTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/qcd)
install(DIRECTORY core/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/qcd/core
  FILES_MATCHING PATTERN "*.hpp")
install(TARGETS qcd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(EXPORT qcdTargets NAMESPACE qcd:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/qcd)
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/qcdConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/qcdConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/qcd)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/qcdConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/qcdConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/qcdConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/qcd)
