# Depth odometry and trajectory scoring. The real-data test reads TUM fr1_xyz
# from TRAVD_TUM_FR1_XYZ_DIR (the top-level CMakeLists.txt) and skips with a message without it.
travd_test(odometry
  SOURCES test_depth_odometry.cpp test_odometry_steady.cpp test_odometry_real.cpp test_odometry_config.cpp
          test_trajectory_score.cpp test_point_to_plane.cpp test_motion_model.cpp test_local_normals.cpp
  DEPS travd_odometry travd_eval travd_normals travd_sim travd_acquire)
target_compile_definitions(test_odometry PRIVATE TRAVD_TUM_FR1_XYZ_DIR="${TRAVD_TUM_FR1_XYZ_DIR}")

# `travd odometry` end to end on a simulated drive (label "replay", like the
# other command tests).
add_test(NAME odometry_command
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/odometry_command.sh $<TARGET_FILE:travd-sim> $<TARGET_FILE:travd>
                 ${CMAKE_CURRENT_BINARY_DIR}/command)
set_tests_properties(odometry_command PROPERTIES LABELS replay TIMEOUT 300)
