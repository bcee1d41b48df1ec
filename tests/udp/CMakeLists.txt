travd_test(udp SOURCES test_udp_map.cpp DEPS travd_udp LABELS unit)
