travd_test(imu
  SOURCES test_xsens_can.cpp test_gravity_estimator.cpp test_can_imu.cpp
  DEPS travd_imu)
