# qcd::design: gain synthesis, fitting and identification with Ceres.
add_library(qcd_design STATIC
  identify/flight_log.cpp
  identify/parameters.cpp
  identify/segment_cost.cpp
  identify/equation_error.cpp
  identify/identifiability.cpp
  identify/identify.cpp
  identify/validation.cpp
  identify/excitation.cpp
  synthesize.cpp
  fit.cpp
  design_cost_10.cpp
  design_cost_18.cpp
  design_cost_30.cpp
  design_cost_50.cpp
)
add_library(qcd::design ALIAS qcd_design)
target_link_libraries(qcd_design PUBLIC qcd::core Ceres::ceres)
# The flattened 50-lane synthesis run (design/design_cost.hpp): 1.4-1.5x faster
# synthesis of 50 parameters for 2 min more compiling of one file. On by
# default since session 13 (the design loop's inner loop); OFF for quick builds.
option(QCD_FLATTEN_DESIGN_JETS "flatten the Jet<50> synthesis run (faster 50-parameter synthesis, 2 min more compiling)" ON)
if(QCD_FLATTEN_DESIGN_JETS)
  target_compile_definitions(qcd_design PUBLIC QCD_FLATTEN_DESIGN_JETS=1)
endif()
qcd_warnings(qcd_design)
