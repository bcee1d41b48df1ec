travd_stage(fuse SOURCES traversability_map.cpp DEPS travd_label)
