# UDP map output: wire format, sender, reassembler. The CRC is core's and the
# window placement fuse's (the shm output shares both).
travd_stage(udp SOURCES map_wire.cpp map_sender.cpp map_reassembler.cpp DEPS travd_fuse travd_core)
# The wire layout lives in a public C header (include/travd/travd_udp.h) that
# the motor controller's firmware includes too.
target_include_directories(travd_udp PUBLIC ${PROJECT_SOURCE_DIR}/include)
