# Real-time support for the daemon's pipeline threads: placement (affinity,
# SCHED_FIFO), lock-free latency histograms and counters, a futex doorbell.
# The event log's ring is a Boost.Lockfree spsc_queue.
find_package(Threads REQUIRED)
find_package(Boost 1.74 REQUIRED)
travd_stage(rt SOURCES thread_placement.cpp latency_histogram.cpp doorbell.cpp
  DEPS travd_core Threads::Threads Boost::headers)
