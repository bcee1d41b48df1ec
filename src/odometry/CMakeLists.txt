# Depth odometry (issue 8): point-to-plane ICP against a keyframe, pure.
travd_stage(odometry
  SOURCES odometry_config.cpp odometry_types.cpp keyframe_model.cpp point_to_plane.cpp degeneracy.cpp
          depth_odometry.cpp
  DEPS travd_core)
