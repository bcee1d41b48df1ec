# The package's unit under a real systemd (run_systemd_vm.sh, README
# "systemd"): the .deb of tests/package installed and run in a Debian 12 VM
# with systemd as PID 1, on the vm_daemon_sequence replay of tests/vm.
# Sanitizer builds ship no package (tests/package returns early there too).
if(TRAVD_SANITIZE OR NOT TARGET travd OR NOT DEFINED TRAVD_VM_DAEMON_DATA)
  return()
endif()
add_test(NAME vm_systemd_unit
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_systemd_vm.sh
          --deb ${PROJECT_BINARY_DIR}/tests/package/deb/travd_${PROJECT_VERSION}_${TRAVD_DEB_ARCH}.deb
          --data-dir ${TRAVD_VM_DAEMON_DATA}/seq
          --cache-dir ${PROJECT_BINARY_DIR}/vm-cache
          --work-dir ${CMAKE_CURRENT_BINARY_DIR}/work)
# The first run also debootstraps the Debian root (cached in vm-cache after).
set_tests_properties(vm_systemd_unit PROPERTIES LABELS "vm;package" SKIP_RETURN_CODE 77 TIMEOUT 1500
                     FIXTURES_REQUIRED "travd_deb;vm_daemon_data" RESOURCE_LOCK travd_vm)
