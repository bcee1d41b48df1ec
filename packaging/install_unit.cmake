# Installs the systemd unit; runs at install time (install(CODE) in
# Packaging.cmake), where CMAKE_INSTALL_PREFIX is this install's prefix.
# TRAVD_UNIT_SOURCE: systemd/travd.service, whose ExecStart names
# /usr/local/bin/travd (what scripts/install.sh installs).
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  # Debian 12's place for packaged units (where dh_installsystemd puts them).
  set(unit_dir /lib/systemd/system)
else()
  # /usr/local/lib/systemd/system is in systemd's unit search path.
  set(unit_dir ${CMAKE_INSTALL_PREFIX}/lib/systemd/system)
endif()
file(READ "${TRAVD_UNIT_SOURCE}" unit)
set(shipped "ExecStart=/usr/local/bin/travd ")
string(FIND "${unit}" "\n${shipped}" at)
if(at EQUAL -1)
  message(FATAL_ERROR "${TRAVD_UNIT_SOURCE}: no line '${shipped}...' to point at ${CMAKE_INSTALL_PREFIX}/bin")
endif()
string(REPLACE "\n${shipped}" "\nExecStart=${CMAKE_INSTALL_PREFIX}/bin/travd " unit "${unit}")
set(dest "$ENV{DESTDIR}${unit_dir}/travd.service")
message(STATUS "Installing: ${dest}")
file(WRITE "${dest}" "${unit}")
file(CHMOD "${dest}" PERMISSIONS OWNER_READ OWNER_WRITE GROUP_READ WORLD_READ)
list(APPEND CMAKE_INSTALL_MANIFEST_FILES "${unit_dir}/travd.service")
