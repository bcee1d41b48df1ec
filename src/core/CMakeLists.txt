travd_stage(core SOURCES geometry.cpp crc32.cpp DEPS Eigen3::Eigen)
