find_package(Threads REQUIRED)
travd_test(core SOURCES test_geometry.cpp test_triple_buffer.cpp test_crc32.cpp test_value_range.cpp DEPS travd_core Threads::Threads)
