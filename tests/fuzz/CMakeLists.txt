# libFuzzer targets (configure with clang and -DQCD_BUILD_FUZZ=ON; scripts/fuzz does).
# The CSV and gains readers are built from their own sources only, so that
# their targets do not wait for the whole of qcd::app (design, verify).
add_executable(fuzz_case_file fuzz_case_file.cpp)
target_link_libraries(fuzz_case_file PRIVATE qcd::app)
add_executable(fuzz_csv fuzz_csv.cpp ${PROJECT_SOURCE_DIR}/app/csv.cpp)
target_link_libraries(fuzz_csv PRIVATE qcd::core)
add_executable(fuzz_gains fuzz_gains.cpp ${PROJECT_SOURCE_DIR}/app/gains_file.cpp ${PROJECT_SOURCE_DIR}/app/yaml_reader.cpp)
target_link_libraries(fuzz_gains PRIVATE qcd::core yaml-cpp)
foreach(target fuzz_case_file fuzz_csv fuzz_gains)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
