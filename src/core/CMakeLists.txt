travd_stage(core SOURCES geometry.cpp DEPS Eigen3::Eigen)
