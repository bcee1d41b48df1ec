# travctl: field-diagnostics client for travd's status socket.
add_executable(travctl main.cpp dashboard.cpp snapshot_picture.cpp)
target_link_libraries(travctl PRIVATE travd_status travd_io CLI11::CLI11 travd_warnings travd_version)
