travd_test(io SOURCES test_map_files.cpp test_map_score.cpp test_rasterize.cpp DEPS travd_io)
