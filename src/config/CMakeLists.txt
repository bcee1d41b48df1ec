travd_stage(config SOURCES config.cpp config_table.cpp
  DEPS travd_normals travd_fuse travd_pipeline travd_pose travd_imu travd_kinect travd_shm travd_udp travd_status
       tomlplusplus::tomlplusplus)
