find_package(Boost 1.74 REQUIRED)
travd_stage(daemon
  SOURCES daemon.cpp pipeline_state.cpp frame_pool.cpp acquire_stage.cpp normals_stage.cpp label_stage.cpp
          fuse_stage.cpp status_document.cpp depth_source.cpp gravity_choice.cpp
  DEPS travd_pipeline travd_acquire travd_imu travd_kinect travd_pose travd_rt travd_shm travd_udp travd_status
       travd_config Boost::headers)
