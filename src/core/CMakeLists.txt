travd_stage(core SOURCES geometry.cpp crc32.cpp axis_permutation.cpp value_range.cpp DEPS Eigen3::Eigen)
