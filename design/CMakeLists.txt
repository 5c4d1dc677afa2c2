# qcd::design: gain synthesis, fitting and identification with Ceres.
add_library(qcd_design STATIC
  identify/flight_log.cpp
  identify/parameters.cpp
  identify/segment_cost.cpp
  identify/equation_error.cpp
  identify/identifiability.cpp
  identify/identify.cpp
  synthesize.cpp
  fit.cpp
  design_cost_4.cpp
  design_cost_10.cpp
  design_cost_18.cpp
  design_cost_30.cpp
  design_cost_50.cpp
)
add_library(qcd::design ALIAS qcd_design)
target_link_libraries(qcd_design PUBLIC qcd::core Ceres::ceres)
qcd_warnings(qcd_design)
