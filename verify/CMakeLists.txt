# qcd::verify: interval arithmetic, worst-case bounds (Ipopt + branch and
# bound) and certificates. Interval code needs -frounding-math so the compiler
# does not fold or reorder across the rounding-mode switches of Boost.Interval;
# it is PUBLIC so that every target including verify/interval.hpp gets it.
add_library(qcd_verify STATIC
  bound.cpp
  branch_and_bound.cpp
  certify/box.cpp
  certify/check_box.cpp
  certify/dplus_cache.cpp
  certify/margin.cpp
  certify/paving.cpp
  certification.cpp
  falsify.cpp
  montecarlo.cpp
  proof/error_system.cpp
  proof/sigma_bound.cpp
  tilt_feasibility.cpp
  worst_case_nlp.cpp
)
add_library(qcd::verify ALIAS qcd_verify)
target_link_libraries(qcd_verify PUBLIC qcd::core Boost::headers PkgConfig::IPOPT)
# falsify.cpp differentiates whole runs with ceres::Jet (header only).
target_link_libraries(qcd_verify PRIVATE Ceres::ceres)
target_compile_options(qcd_verify PUBLIC -frounding-math)
qcd_warnings(qcd_verify)
