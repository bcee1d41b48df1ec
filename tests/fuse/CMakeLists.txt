travd_test(fuse SOURCES test_traversability_map.cpp test_cell_summary.cpp test_map_window.cpp test_map_cell.cpp test_height_rules.cpp DEPS travd_fuse)
