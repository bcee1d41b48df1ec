add_library(travd_catch_main STATIC catch_main.cpp)
target_link_libraries(travd_catch_main PUBLIC Catch2::Catch2)

# Tests mirror src/ (one folder per stage library) and tools/sim; e2e runs
# the whole engine on simulated scenes, vm the CAN paths on a real kernel,
# package the Debian package (and the unit under a real systemd), soak the
# whole daemon for a while.
foreach(folder core normals grid label fuse shm udp service status io acquire kinect config pipeline odometry rt pose daemon app
        sim e2e vm package vm-systemd soak)
  add_subdirectory(${folder})
endforeach()
