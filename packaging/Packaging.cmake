# The Debian package (README "Debian package"): CPack's DEB generator over the
# same install() rules `scripts/install.sh` runs, so one list (the install()
# calls of src/app, tools and this file) says what is installed.
#
# Components (CMAKE_INSTALL_DEFAULT_COMPONENT_NAME is "travd" in the top-level
# CMakeLists.txt):
#   travd   binaries, public C headers, the systemd unit   (install.sh, package)
#   config  /etc/travd/robot.toml                           (install.sh only when absent; package: a conffile)
#   debian  /usr/share/doc/travd/{copyright,changelog.gz}   (package only)
# The package holds every component (CPack's one-package mode).
include(GNUInstallDirs)
# cpack (and `make install`) install what is built and build nothing: the
# package test packs the tree the suite just built, and scripts/package.sh
# builds the installed targets first.
set(CMAKE_SKIP_INSTALL_ALL_DEPENDENCY TRUE)

# The unit: systemd/travd.service with ExecStart pointing at the travd of the
# prefix this install uses, known only at install time (/usr/local for
# install.sh, /usr for the package).
install(CODE "set(TRAVD_UNIT_SOURCE \"${PROJECT_SOURCE_DIR}/systemd/travd.service\")
include(\"${CMAKE_CURRENT_LIST_DIR}/install_unit.cmake\")")

# Absolute: the robot's file is /etc/travd/robot.toml whatever the prefix (the
# unit's ExecStart names it).
install(FILES ${PROJECT_SOURCE_DIR}/config/robot.toml DESTINATION /etc/travd COMPONENT config)

# A manual page per installed program, from its own --help and --version
# (packaging/man_page.sh, help2man): built with the programs, installed with them.
find_program(TRAVD_HELP2MAN help2man)
if(TRAVD_HELP2MAN)
  set(man_pages "")
  foreach(program IN LISTS TRAVD_INSTALLED_PROGRAMS)
    set(page ${PROJECT_BINARY_DIR}/man/${program}.1.gz)
    add_custom_command(OUTPUT ${page}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/man
      COMMAND ${CMAKE_CURRENT_LIST_DIR}/man_page.sh $<TARGET_FILE:${program}> 1 ${page}
      DEPENDS ${program} ${CMAKE_CURRENT_LIST_DIR}/man_page.sh VERBATIM)
    list(APPEND man_pages ${page})
  endforeach()
  add_custom_target(travd_man_pages ALL DEPENDS ${man_pages})
  add_dependencies(travd_installed travd_man_pages)
  install(FILES ${man_pages} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1 COMPONENT travd)
else()
  message(STATUS "help2man not found: no manual pages (scripts/install-deps.sh installs it)")
endif()

set(TRAVD_CHANGELOG ${PROJECT_BINARY_DIR}/packaging/changelog)
string(TIMESTAMP TRAVD_CHANGELOG_DATE "%a, %d %b %Y %H:%M:%S +0000" UTC)  # honours SOURCE_DATE_EPOCH
configure_file(${CMAKE_CURRENT_LIST_DIR}/debian/changelog.in ${TRAVD_CHANGELOG} @ONLY)
install(FILES ${CMAKE_CURRENT_LIST_DIR}/debian/copyright DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT debian)
# gzip -n: no timestamp in the header (reproducible; lintian checks it).
install(CODE "execute_process(COMMAND gzip -9n -c \"${TRAVD_CHANGELOG}\"
  OUTPUT_FILE \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DOCDIR}/changelog.gz\" COMMAND_ERROR_IS_FATAL ANY)
list(APPEND CMAKE_INSTALL_MANIFEST_FILES \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DOCDIR}/changelog.gz\")"
  COMPONENT debian)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME travd)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "travd maintainers <maintainers@users.noreply.travd.example>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "traversability map daemon for a robot with a depth camera")
set(CPACK_PACKAGE_DESCRIPTION "travd decides which ground in front of a small mobile robot is safe to
drive on, from a Kinect-style depth camera alone, and fuses that decision
over time into a map served on shared memory, UDP and a status socket.
.
This package holds the daemon (travd, run by travd.service, installed
disabled), its tools (travctl, travd-shm-read, travd-udp-recv,
travd-odom-send, canimu_send), the C headers controllers compile against,
and /etc/travd/robot.toml.")
# DESTDIR staging: the absolute destinations (/etc/travd, /lib/systemd/system)
# land in the package, and the install-time CMAKE_INSTALL_PREFIX is /usr.
set(CPACK_SET_DESTDIR ON)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_INSTALL_PREFIX /usr)  # what the install step sees as CMAKE_INSTALL_PREFIX
set(CPACK_STRIP_FILES ON)
set(CMAKE_INSTALL_DEFAULT_DIRECTORY_PERMISSIONS
  OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# adduser: postinst creates the travd account. systemd is what runs the unit,
# but travd runs without it too (travd run by hand), so only recommended.
set(CPACK_DEBIAN_PACKAGE_DEPENDS "adduser")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "systemd")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
  ${CMAKE_CURRENT_LIST_DIR}/debian/conffiles
  ${CMAKE_CURRENT_LIST_DIR}/debian/postinst
  ${CMAKE_CURRENT_LIST_DIR}/debian/prerm
  ${CMAKE_CURRENT_LIST_DIR}/debian/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)
