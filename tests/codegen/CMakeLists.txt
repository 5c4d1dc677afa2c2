find_program(QCD_HOST_CC NAMES gcc cc REQUIRED)
# scripts/setup installs it (gcc-arm-none-eabi, libnewlib-arm-none-eabi); without it the ARM test fails, naming it.
find_program(QCD_ARM_CC NAMES arm-none-eabi-gcc)
find_program(QCD_ARM_SIZE NAMES arm-none-eabi-size)
find_program(QCD_QEMU_ARM NAMES qemu-system-arm)
qcd_add_test(test_export LABEL codegen COST 60 SOURCES test_export.cpp LIBS qcd::app ${CMAKE_DL_LIBS})
target_include_directories(test_export PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_export PRIVATE QCD_EXE="$<TARGET_FILE:qcd>" QCD_HOST_CC="${QCD_HOST_CC}"
                           QCD_ARM_CC="${QCD_ARM_CC}" QCD_ARM_SIZE="${QCD_ARM_SIZE}"
                           QCD_QEMU_ARM="${QCD_QEMU_ARM}")
add_dependencies(test_export qcd)
