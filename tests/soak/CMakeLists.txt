# Soak (issue 11): the whole daemon on a looping fast replay with every
# consumer attached. The suite runs 2 minutes of it; tests/soak/soak.sh
# BUILD_DIR runs the hour (README "Soak").
add_test(NAME soak_2min
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/soak.sh ${PROJECT_BINARY_DIR} --seconds 120 --warmup-s 40 --sample-s 5)
# It keeps a core busy: not beside the qemu tests (emulation on a busy host
# slows their daemons below what their checks wait for).
set_tests_properties(soak_2min PROPERTIES LABELS soak TIMEOUT 400 RESOURCE_LOCK travd_vm)
