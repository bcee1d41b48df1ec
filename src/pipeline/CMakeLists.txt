travd_stage(pipeline SOURCES engine.cpp DEPS travd_normals travd_fuse)
