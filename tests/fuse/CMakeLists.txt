travd_test(fuse SOURCES test_traversability_map.cpp test_cell_summary.cpp test_map_window.cpp DEPS travd_fuse)
