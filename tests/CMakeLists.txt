add_library(travd_catch_main STATIC catch_main.cpp)
target_link_libraries(travd_catch_main PUBLIC Catch2::Catch2)

# Real Kinect v1 data (TUM freiburg1_xyz) beside the checkout, never copied
# into it; tests that use it say "skipped" when it is absent.
set(TRAVD_TUM_FR1_XYZ_DIR "${PROJECT_SOURCE_DIR}/../shared/data/tum_fr1_xyz" CACHE PATH
  "TUM RGB-D freiburg1_xyz (depth, groundtruth, accelerometer_kinect)")

# Tests mirror src/ (one folder per stage library) and tools/sim; e2e runs
# the whole engine on simulated scenes, vm the CAN paths on a real kernel.
foreach(folder core normals grid label fuse shm udp service status io acquire kinect config pipeline rt pose daemon app
        sim e2e vm)
  add_subdirectory(${folder})
endforeach()
