# Trajectory scoring (ATE / RPE, TUM definitions) and TUM trajectory files.
travd_stage(eval SOURCES trajectory_score.cpp tum_trajectory.cpp DEPS travd_core)
