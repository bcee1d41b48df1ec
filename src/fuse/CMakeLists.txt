travd_stage(fuse SOURCES traversability_map.cpp cell_summary.cpp DEPS travd_label)
