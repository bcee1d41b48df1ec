travd_test(core SOURCES test_geometry.cpp DEPS travd_core)
