# Whole-daemon tests (label "daemon"): the real travd binary runs `travd run`
# on a simulated replay and on Debian's fakenect shim, observed from outside
# through sd_notify, shared memory (a separate C reader process), UDP, the
# status socket, signals and exit codes.

# The controller stand-in: a C99 program that knows only the public header.
enable_language(C)
add_executable(daemon_shm_probe shm_probe.c)
set_target_properties(daemon_shm_probe PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_include_directories(daemon_shm_probe PRIVATE ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(daemon_shm_probe PRIVATE rt)
# travd_warnings carries C++-only flags, so the C program states the policy itself.
target_compile_options(daemon_shm_probe PRIVATE -Wall -Wextra -Wconversion -Wpedantic -Wshadow
  $<$<BOOL:${TRAVD_WERROR}>:-Werror>)

pkg_get_variable(TRAVD_DTEST_FREENECT_LIBDIR libfreenect libdir)
set(TRAVD_DTEST_FAKENECT_DIR ${TRAVD_DTEST_FREENECT_LIBDIR}/fakenect)

travd_test(daemon_whole
  SOURCES test_daemon_replay.cpp test_daemon_kinect.cpp test_daemon_equivalence.cpp test_daemon_icp.cpp
  DEPS travd_app travd_udp travd_acquire travd_kinect travd_config nlohmann_json::nlohmann_json rt
  LABELS daemon)
target_compile_definitions(test_daemon_whole PRIVATE
  TRAVD_DTEST_TRAVD="$<TARGET_FILE:travd>"
  TRAVD_DTEST_SIM="$<TARGET_FILE:travd-sim>"
  TRAVD_DTEST_SHM_PROBE="$<TARGET_FILE:daemon_shm_probe>"
  TRAVD_DTEST_FAKENECT_DIR="${TRAVD_DTEST_FAKENECT_DIR}")
add_dependencies(test_daemon_whole travd travd-sim daemon_shm_probe)

# Signals from outside: SIGHUP / SIGUSR1 / SIGUSR2, a SIGTERM while the config loads.
# And writer death as the reference shm reader sees it (SIGSTOP, kill -9, restart),
# and the odometry plausibility gate seen through status and shm.
travd_test(daemon_signals SOURCES test_daemon_signals.cpp test_daemon_liveness.cpp test_daemon_odometry.cpp
  DEPS travd_app travd_udp travd_acquire travd_kinect travd_config nlohmann_json::nlohmann_json rt LABELS daemon)
target_compile_definitions(test_daemon_signals PRIVATE
  TRAVD_DTEST_TRAVD="$<TARGET_FILE:travd>"
  TRAVD_DTEST_SIM="$<TARGET_FILE:travd-sim>"
  TRAVD_DTEST_SHM_PROBE="$<TARGET_FILE:daemon_shm_probe>"
  TRAVD_DTEST_SHM_READ="$<TARGET_FILE:travd-shm-read>"
  TRAVD_DTEST_FAKENECT_DIR="${TRAVD_DTEST_FAKENECT_DIR}")
add_dependencies(test_daemon_signals travd travd-sim daemon_shm_probe travd-shm-read)

# The pipeline in-process (lead's): allocations, drops, staleness, stop, progress.
travd_test(daemon_pipeline SOURCES test_pipeline.cpp test_gravity_choice.cpp test_replay_source.cpp DEPS travd_daemon)

# The frame pool and its normals buffers.
travd_test(frame_pool SOURCES test_frame_pool.cpp DEPS travd_daemon LABELS unit)

# The snapshot's path ring (kept on the daemon's main thread).
travd_test(pose_trail SOURCES test_pose_trail.cpp DEPS travd_core LABELS unit)
