add_subdirectory(sim)
add_subdirectory(canimu)
add_subdirectory(travd-shm-read)
add_subdirectory(travd-udp-recv)
add_subdirectory(travctl)
add_subdirectory(travd-odom-send)

# `cmake --install BUILD` (scripts/install.sh): the daemon and the tools the
# robot's operators use, plus the public C headers controllers compile against.
# `travd_installed` builds exactly what is installed, so scripts/install.sh
# works after any partial build (scripts/demo.sh builds only what it runs).
include(GNUInstallDirs)
add_custom_target(travd_installed)
add_dependencies(travd_installed travd)
set(installed_programs travd)
foreach(tool travctl travd-shm-read travd-udp-recv travd-odom-send canimu_send)
  if(TARGET ${tool})
    install(TARGETS ${tool} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
    add_dependencies(travd_installed ${tool})
    list(APPEND installed_programs ${tool})
  endif()
endforeach()
# Their manual pages (packaging/Packaging.cmake) are made from this list.
set(TRAVD_INSTALLED_PROGRAMS ${installed_programs} PARENT_SCOPE)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/travd DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.h")
