# qcd::codegen: allocation-free C flight code from a controller
# configuration (issue 22), above core/.
add_library(qcd_codegen STATIC c_controller.cpp host_controller.cpp)
add_library(qcd::codegen ALIAS qcd_codegen)
target_link_libraries(qcd_codegen PUBLIC qcd::core ${CMAKE_DL_LIBS})
qcd_warnings(qcd_codegen)
