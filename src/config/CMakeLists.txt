travd_stage(config SOURCES config.cpp DEPS travd_normals travd_fuse travd_pipeline travd_pose tomlplusplus::tomlplusplus)
