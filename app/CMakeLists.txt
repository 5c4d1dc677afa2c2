# qcd::app: case loading and validation, file formats, one function per command.
add_library(qcd_app
  bound_case.cpp
  bound_command.cpp
  case_file.cpp
  certify_case.cpp
  certify_command.cpp
  closed_loop_case.cpp
  design_case.cpp
  design_command.cpp
  export_command.cpp
  falsification_json.cpp
  falsify_case.cpp
  falsify_command.cpp
  montecarlo_command.cpp
  motor_lag_sweep.cpp
  report_command.cpp
  requirements_case.cpp
  reproduce_command.cpp
  csv.cpp
  interrupt.cpp
  fracop_command.cpp
  controller_file.cpp
  vehicle_file.cpp
  identify_case.cpp
  identify_command.cpp
  simulate_command.cpp
  synthesize_case.cpp
  synthesize_command.cpp
  version.cpp
  yaml_reader.cpp
)
add_library(qcd::app ALIAS qcd_app)
target_link_libraries(qcd_app PUBLIC qcd::core qcd::design qcd::verify qcd::loop qcd::codegen qcd::reports yaml-cpp
                      nlohmann_json::nlohmann_json)
target_compile_definitions(qcd_app PRIVATE QCD_VERSION="${PROJECT_VERSION}")
set_source_files_properties(reproduce_command.cpp PROPERTIES COMPILE_DEFINITIONS QCD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
qcd_warnings(qcd_app)

add_executable(qcd main.cpp)
target_link_libraries(qcd PRIVATE qcd::app CLI11::CLI11)
qcd_warnings(qcd)
