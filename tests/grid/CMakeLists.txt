travd_test(grid SOURCES test_sparse_grid.cpp test_cell_keys.cpp test_footprint_skip.cpp DEPS travd_grid)
