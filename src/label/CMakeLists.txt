travd_stage(label SOURCES labeller.cpp drop_edges.cpp DEPS travd_grid)
