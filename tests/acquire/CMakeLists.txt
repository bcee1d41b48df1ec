travd_test(acquire SOURCES test_tum_sequence.cpp DEPS travd_acquire)
