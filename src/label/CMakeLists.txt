travd_stage(label SOURCES labeller.cpp DEPS travd_grid)
