travd_test(rt SOURCES test_latency_histogram.cpp test_doorbell.cpp test_thread_placement.cpp
  DEPS travd_rt LABELS unit)
