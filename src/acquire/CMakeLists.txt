travd_stage(acquire SOURCES tum_sequence.cpp DEPS travd_io)
# Gravity from an Xsens IMU over SocketCAN: the decoder is pure, the socket is
# the only Linux-specific part.
pkg_check_modules(SOCKETCAN REQUIRED IMPORTED_TARGET libsocketcan)
travd_stage(imu SOURCES xsens_can.cpp can_imu.cpp DEPS travd_core PkgConfig::SOCKETCAN)
