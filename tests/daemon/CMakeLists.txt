# The pipeline in-process: allocations, drops, staleness, stop, progress.
travd_test(daemon_pipeline SOURCES test_pipeline.cpp DEPS travd_daemon)
