# Depth odometry and trajectory scoring. The real-data test reads TUM fr1_xyz
# from ../shared/data (beside the clone) and skips with a message without it.
set(TRAVD_FR1_XYZ_DIR "${PROJECT_SOURCE_DIR}/../shared/data/tum_fr1_xyz" CACHE PATH
    "TUM freiburg1_xyz sequence for the odometry test and benchmark (skipped when absent)")
travd_test(odometry
  SOURCES test_depth_odometry.cpp scratch.cpp
  DEPS travd_odometry travd_eval travd_normals travd_sim travd_acquire)
target_compile_definitions(test_odometry PRIVATE TRAVD_FR1_XYZ_DIR="${TRAVD_FR1_XYZ_DIR}")
