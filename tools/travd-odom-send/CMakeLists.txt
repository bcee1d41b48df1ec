# travd-odom-send: sends robot-base odometry datagrams (include/travd/travd_odom.h)
# to travd, a constant pose or a TUM groundtruth.txt replayed in real time.
add_executable(travd-odom-send main.cpp)
target_link_libraries(travd-odom-send PRIVATE travd_pose CLI11::CLI11 travd_warnings travd_version)
