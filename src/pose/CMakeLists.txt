# Pose sources: replay ground truth, UDP odometry from the robot base, none,
# and travd's own depth odometry (icp, icp+udp).
# The odometry wire layout is a public C header (include/travd/travd_odom.h)
# the base's firmware includes; its CRC is core's (the UDP map output's too).
find_package(Threads REQUIRED)
travd_stage(pose SOURCES pose_history.cpp camera_pose.cpp odometry_datagram.cpp udp_odometry.cpp pose_source.cpp
            icp_pose_source.cpp pose_state.cpp
            DEPS travd_core travd_odometry Threads::Threads)
target_include_directories(travd_pose PUBLIC ${PROJECT_SOURCE_DIR}/include)
