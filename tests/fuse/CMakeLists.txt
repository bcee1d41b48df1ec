travd_test(fuse SOURCES test_traversability_map.cpp test_cell_summary.cpp DEPS travd_fuse)
