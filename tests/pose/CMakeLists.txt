travd_test(pose
  SOURCES test_pose_history.cpp test_camera_pose.cpp test_odometry_datagram.cpp test_udp_odometry.cpp
          test_pose_source.cpp test_icp_pose_source.cpp test_pose_state.cpp
  DEPS travd_pose travd_normals travd_sim LABELS unit)
