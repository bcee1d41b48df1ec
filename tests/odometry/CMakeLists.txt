# Depth odometry and trajectory scoring. The real-data test reads TUM fr1_xyz
# from TRAVD_FR1_XYZ_DIR (src/CMakeLists.txt) and skips with a message without it.
travd_test(odometry
  SOURCES test_depth_odometry.cpp test_odometry_steady.cpp test_odometry_real.cpp test_odometry_config.cpp
          test_trajectory_score.cpp test_point_to_plane.cpp
  DEPS travd_odometry travd_eval travd_normals travd_sim travd_acquire)
target_compile_definitions(test_odometry PRIVATE TRAVD_FR1_XYZ_DIR="${TRAVD_FR1_XYZ_DIR}")
