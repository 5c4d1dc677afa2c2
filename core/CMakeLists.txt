add_library(qcd_core
  params.cpp
  simulate.cpp
  trajectories.cpp
  metrics.cpp
  record_metrics.cpp
  parallel.cpp
  distributed.cpp
  requirements.cpp
  disturbance_model.cpp
  dryden.cpp
  controllers/controller.cpp
)
add_library(qcd::core ALIAS qcd_core)
set_target_properties(qcd_core PROPERTIES EXPORT_NAME core)
if(QCD_SANITIZE OR QCD_BUILD_FUZZ)
  # Instrumented static libraries need the sanitizer runtimes in whatever
  # links them, also a project using the installed package.
  target_link_options(qcd_core INTERFACE -fsanitize=address,undefined)
endif()
target_include_directories(qcd_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/qcd>)
find_package(Threads REQUIRED)
target_link_libraries(qcd_core PUBLIC Eigen3::Eigen Threads::Threads PRIVATE TBB::tbb)
target_compile_features(qcd_core PUBLIC cxx_std_20)
if(QCD_WITH_MPI)
  target_compile_definitions(qcd_core PRIVATE QCD_WITH_MPI=1)
  target_link_libraries(qcd_core PRIVATE MPI::MPI_CXX)
endif()
qcd_warnings(qcd_core)
