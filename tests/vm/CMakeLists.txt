# The CAN IMU reader against a real Linux CAN stack: a static test binary run
# inside qemu by run_vm_test.sh (exit 77 = not run, reported as skipped).
#
# Static, so the initramfs needs no shared libraries. travd_imu links
# libsocketcan.so by full path (pkg-config), which a static link cannot use,
# so the IMU sources are compiled in here and -lsocketcan resolves to the .a.
# Static binaries cannot carry the sanitizer runtimes; the sanitizer builds skip the VM.
if(TRAVD_SANITIZE)
  return()
endif()
add_executable(vm_can_test vm_can_test.cpp
  ${PROJECT_SOURCE_DIR}/src/acquire/xsens_can.cpp ${PROJECT_SOURCE_DIR}/src/acquire/can_imu.cpp)
target_include_directories(vm_can_test PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(vm_can_test PRIVATE travd_core socketcan travd_warnings)
target_link_options(vm_can_test PRIVATE -static)

# tools/canimu is added before tests/, so its sender is known here when built.
set(vm_extra_args "")
if(TARGET canimu_send)
  set(vm_extra_args --canimu-send $<TARGET_FILE:canimu_send>)
  add_dependencies(vm_can_test canimu_send)
endif()

add_test(NAME vm_can_imu
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_vm_test.sh
          --test-binary $<TARGET_FILE:vm_can_test>
          --cache-dir ${PROJECT_BINARY_DIR}/vm-cache
          --work-dir ${CMAKE_CURRENT_BINARY_DIR}/vm-work
          ${vm_extra_args})
set_tests_properties(vm_can_imu PROPERTIES LABELS vm SKIP_RETURN_CODE 77 TIMEOUT 600)
