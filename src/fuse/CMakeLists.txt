travd_stage(fuse SOURCES traversability_map.cpp map_cell.cpp height_rules.cpp cell_summary.cpp map_window.cpp DEPS travd_label)
