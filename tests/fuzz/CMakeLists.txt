# libFuzzer targets (configure with clang and -DQCD_BUILD_FUZZ=ON; scripts/fuzz does).
# The CSV reader is built from its own source only, so that its target does
# not wait for the whole of qcd::app (design, verify); the controller-file
# reader reads its nominal vehicle with the case reader, so it links qcd::app.
add_executable(fuzz_case_file fuzz_case_file.cpp)
target_link_libraries(fuzz_case_file PRIVATE qcd::app)
add_executable(fuzz_csv fuzz_csv.cpp ${PROJECT_SOURCE_DIR}/app/csv.cpp)
target_link_libraries(fuzz_csv PRIVATE qcd::core)
add_executable(fuzz_gains fuzz_gains.cpp)
target_link_libraries(fuzz_gains PRIVATE qcd::app)
foreach(target fuzz_case_file fuzz_csv fuzz_gains)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
