# canimu_send: plays an Xsens MTi-600 on a CAN interface (bench tests without the sensor).
add_executable(canimu_send canimu_send.cpp)
target_link_libraries(canimu_send PRIVATE travd_imu CLI11::CLI11 travd_warnings travd_version)
