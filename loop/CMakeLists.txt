# qcd::loop: the certified design loop of SPEC §12, above design/ and verify/
# (neither of which uses the other).
add_library(qcd_loop STATIC design_loop.cpp requirement_penalties.cpp)
add_library(qcd::loop ALIAS qcd_loop)
target_link_libraries(qcd_loop PUBLIC qcd::design qcd::verify)
qcd_warnings(qcd_loop)
