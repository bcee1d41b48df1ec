# Real-time support for the daemon's pipeline threads: placement (affinity,
# SCHED_FIFO), lock-free latency histograms and counters, a futex doorbell.
find_package(Threads REQUIRED)
travd_stage(rt SOURCES thread_placement.cpp latency_histogram.cpp doorbell.cpp
  DEPS travd_core Threads::Threads)
