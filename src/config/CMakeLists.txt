travd_stage(config SOURCES config.cpp DEPS travd_normals travd_fuse tomlplusplus::tomlplusplus)
