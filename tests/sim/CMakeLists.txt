# The simulator (tools/sim): ray caster, Kinect model, trajectories, renderer,
# TUM writer, ground truth and the wheel-odometry-like trajectory.
travd_test(sim
  SOURCES test_raycast.cpp test_kinect_model.cpp test_trajectory.cpp test_renderer.cpp test_tum_writer.cpp
          test_ground_truth.cpp test_wheel_odometry.cpp test_random_scene.cpp
  DEPS travd_sim)
