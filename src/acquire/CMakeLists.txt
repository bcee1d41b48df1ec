travd_stage(acquire SOURCES tum_sequence.cpp DEPS travd_io)
# Gravity from an Xsens IMU over SocketCAN: the decoder is pure, the socket is
# the only Linux-specific part.
travd_stage(imu SOURCES xsens_can.cpp can_imu.cpp DEPS travd_core)
