add_subdirectory(sim)
add_subdirectory(canimu)
add_subdirectory(travd-shm-read)
add_subdirectory(travd-udp-recv)
add_subdirectory(travctl)
add_subdirectory(travd-odom-send)

# `cmake --install BUILD` (scripts/install.sh): the daemon and the tools the
# robot's operators use, plus the public C headers controllers compile against.
include(GNUInstallDirs)
foreach(tool travctl travd-shm-read travd-udp-recv travd-odom-send canimu_send)
  if(TARGET ${tool})
    install(TARGETS ${tool} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endforeach()
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/travd DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.h")
