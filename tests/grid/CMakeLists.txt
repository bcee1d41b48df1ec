travd_test(grid SOURCES test_sparse_grid.cpp DEPS travd_grid)
