travd_stage(pipeline SOURCES frame_steps.cpp engine.cpp DEPS travd_normals travd_fuse)
