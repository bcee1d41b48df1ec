travd_stage(grid SOURCES sparse_grid.cpp DEPS travd_core)
