travd_test(service SOURCES test_sd_notify.cpp DEPS travd_service LABELS unit)

# The shipped unit file must pass `systemd-analyze verify` silently.
add_test(NAME service_unit_verify
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/verify_unit.sh ${PROJECT_SOURCE_DIR}/systemd/travd.service)
set_tests_properties(service_unit_verify PROPERTIES LABELS unit SKIP_RETURN_CODE 77 TIMEOUT 30)
