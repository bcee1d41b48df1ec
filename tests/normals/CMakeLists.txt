travd_test(normals SOURCES test_normals.cpp test_normals_alloc.cpp DEPS travd_normals)
