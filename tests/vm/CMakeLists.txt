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
# One VM at a time: they share the kernel cache (the first run downloads into
# it) and two emulated guests on a 2-core host would distort each other's timing.
set_tests_properties(vm_can_imu PROPERTIES LABELS vm SKIP_RETURN_CODE 77 TIMEOUT 600 RESOURCE_LOCK travd_vm)

# The whole daemon in the VM: the real (dynamically linked) travd with every
# library ldd lists, a travd-sim sequence as /data/seq, and vm_daemon_test
# playing the IMU on vcan0 and checking the map in shm and the status socket.
# Needs travd, travd-sim and the Xsens encoders; the orchestrator is static
# like vm_can_test (nlohmann_json and Eigen are header-only).
if(TARGET travd AND TARGET travd-sim)
  add_executable(vm_daemon_test vm_daemon_test.cpp ${PROJECT_SOURCE_DIR}/src/acquire/xsens_can.cpp)
  target_include_directories(vm_daemon_test PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/include)
  target_link_libraries(vm_daemon_test PRIVATE travd_core nlohmann_json::nlohmann_json travd_warnings)
  target_link_options(vm_daemon_test PRIVATE -static)
  add_dependencies(vm_daemon_test travd travd-sim)

  # The sequence is generated at test time (a fixture), not shipped: 60 frames
  # at 320x240 are 2 s of driving, enough for both kinds of cells, and small
  # enough for the initramfs (about 2 MB).
  set(vm_daemon_data ${CMAKE_CURRENT_BINARY_DIR}/vm-daemon-data)
  add_test(NAME vm_daemon_sequence
    COMMAND sh -c "rm -rf '${vm_daemon_data}' && mkdir -p '${vm_daemon_data}' && exec '$<TARGET_FILE:travd-sim>' --scene lab --width 320 --height 240 --frames 60 --no-ground-truth --out '${vm_daemon_data}/seq'")
  set_tests_properties(vm_daemon_sequence PROPERTIES LABELS vm FIXTURES_SETUP vm_daemon_data TIMEOUT 120)
  # tests/vm-systemd replays the same sequence under systemd.
  set(TRAVD_VM_DAEMON_DATA ${vm_daemon_data} PARENT_SCOPE)

  add_test(NAME vm_daemon_can_imu
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_vm_test.sh
            --test-binary $<TARGET_FILE:vm_daemon_test>
            --daemon $<TARGET_FILE:travd>
            --data-dir ${vm_daemon_data}
            --cache-dir ${PROJECT_BINARY_DIR}/vm-cache
            --work-dir ${CMAKE_CURRENT_BINARY_DIR}/vm-daemon-work
            --smp 2)
  set_tests_properties(vm_daemon_can_imu PROPERTIES LABELS vm SKIP_RETURN_CODE 77 TIMEOUT 600
                       FIXTURES_REQUIRED vm_daemon_data RESOURCE_LOCK travd_vm)
endif()
