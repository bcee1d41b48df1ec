# travctl: field-diagnostics client for travd's status socket.
add_executable(travctl main.cpp)
target_link_libraries(travctl PRIVATE travd_status travd_io CLI11::CLI11 travd_warnings)
