# The replay loop is a library of its own: tests/daemon compares the daemon's
# map with it.
travd_stage(app SOURCES sequence_replay.cpp sequence_odometry.cpp frame_pictures.cpp DEPS travd_pipeline travd_acquire travd_config travd_odometry travd_eval)
add_executable(travd main.cpp run_command.cpp replay_command.cpp label_command.cpp bench_command.cpp score_command.cpp odometry_command.cpp)
target_link_libraries(travd PRIVATE travd_app travd_daemon travd_service travd_pipeline travd_odometry travd_eval
  travd_acquire travd_io travd_config CLI11::CLI11 travd_warnings travd_version)
include(GNUInstallDirs)
install(TARGETS travd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
