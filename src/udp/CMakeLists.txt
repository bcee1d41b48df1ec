travd_stage(udp SOURCES udp_map.cpp DEPS travd_fuse)
# The wire layout lives in a public C header (include/travd/travd_udp.h) that
# the motor controller's firmware includes too.
target_include_directories(travd_udp PUBLIC ${PROJECT_SOURCE_DIR}/include)
