# src/acquire: TUM sequences (travd_acquire) and the Xsens IMU over SocketCAN
# (travd_imu: frame decoder, gravity estimator, CAN reader).
travd_test(acquire
  SOURCES test_tum_sequence.cpp test_xsens_can.cpp test_gravity_estimator.cpp test_can_imu.cpp
  DEPS travd_acquire travd_imu)
