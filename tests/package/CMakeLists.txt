# The Debian package (packaging/Packaging.cmake, README "Debian package"):
# built from this tree by cpack, then inspected (package_test.sh), and the
# unit run under a real systemd in qemu (tests/vm-systemd).
# Sanitizer builds package nothing: their binaries are not what ships.
if(TRAVD_SANITIZE OR NOT TARGET travd)
  return()
endif()
set(travd_deb_dir ${CMAKE_CURRENT_BINARY_DIR}/deb)
execute_process(COMMAND dpkg --print-architecture OUTPUT_VARIABLE TRAVD_DEB_ARCH OUTPUT_STRIP_TRAILING_WHITESPACE)
set(TRAVD_DEB_ARCH ${TRAVD_DEB_ARCH} PARENT_SCOPE)  # tests/vm-systemd names the .deb
set(package_test ${CMAKE_CURRENT_SOURCE_DIR}/package_test.sh)
set(package_args --dir ${travd_deb_dir} --version ${PROJECT_VERSION})

add_test(NAME package_deb
  COMMAND ${package_test} build ${package_args} --cpack-config ${PROJECT_BINARY_DIR}/CPackConfig.cmake)
set_tests_properties(package_deb PROPERTIES LABELS package FIXTURES_SETUP travd_deb TIMEOUT 600
                     RESOURCE_LOCK travd_deb)
foreach(step contents lintian verify)
  add_test(NAME package_${step}
    COMMAND ${package_test} ${step} ${package_args} --source-dir ${PROJECT_SOURCE_DIR})
  set_tests_properties(package_${step} PROPERTIES LABELS package FIXTURES_REQUIRED travd_deb TIMEOUT 300
                       SKIP_RETURN_CODE 77 RESOURCE_LOCK travd_deb)
endforeach()
