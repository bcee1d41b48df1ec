travd_test(shm SOURCES test_shm_layout.cpp test_shm_writer.cpp test_shm_torn.cpp DEPS travd_shm)
