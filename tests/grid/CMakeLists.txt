travd_test(grid SOURCES test_sparse_grid.cpp test_cell_keys.cpp DEPS travd_grid)
