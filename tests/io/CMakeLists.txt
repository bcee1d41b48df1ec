travd_test(io SOURCES test_map_files.cpp test_map_picture.cpp test_map_score.cpp test_rasterize.cpp test_png.cpp DEPS travd_io)
