travd_stage(fuse SOURCES traversability_map.cpp cell_summary.cpp map_window.cpp DEPS travd_label)
