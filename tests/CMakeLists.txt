add_library(travd_catch_main STATIC catch_main.cpp)
target_link_libraries(travd_catch_main PUBLIC Catch2::Catch2)

# Tests mirror src/: one executable per stage.
foreach(stage core normals grid label fuse shm udp service status io acquire kinect imu config pipeline odometry rt pose daemon app e2e vm)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${stage}/CMakeLists.txt)
    add_subdirectory(${stage})
  endif()
endforeach()
