travd_test(normals SOURCES test_normals.cpp test_normals_alloc.cpp test_normals_builds.cpp test_normals_rows.cpp DEPS travd_normals)
