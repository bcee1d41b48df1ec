# travd-udp-recv: listens for travd's UDP map output and prints per-map stats.
add_executable(travd-udp-recv main.cpp)
target_link_libraries(travd-udp-recv PRIVATE travd_udp CLI11::CLI11 travd_warnings travd_version)
