travd_test(fuse SOURCES test_traversability_map.cpp DEPS travd_fuse)
