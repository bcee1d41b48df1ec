# Depth odometry (issue 8): point-to-plane ICP against a keyframe, pure.
travd_stage(odometry
  SOURCES odometry_config.cpp odometry_types.cpp local_normals.cpp keyframe_model.cpp point_to_plane.cpp point_to_plane_avx2.cpp
          degeneracy.cpp motion_model.cpp depth_odometry.cpp
  DEPS travd_core)
# As for the normals: only the kernel TU is built for AVX2 and chosen at run
# time, so the library still runs on an x86-64 without it.
set_source_files_properties(point_to_plane_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
