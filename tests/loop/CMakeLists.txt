qcd_add_test(test_design_loop LABEL loop COST 60 SOURCES test_design_loop.cpp LIBS qcd::app)
target_compile_definitions(test_design_loop PRIVATE QCD_EXE="$<TARGET_FILE:qcd>")
add_dependencies(test_design_loop qcd)
qcd_add_test(test_requirement_penalties LABEL loop SOURCES test_requirement_penalties.cpp LIBS qcd::loop)
