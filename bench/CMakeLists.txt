# One benchmark executable per stage plus the whole frame; see README "Benchmarks".
foreach(b normals grid frame)
  add_executable(bench_${b} bench_${b}.cpp)
  target_link_libraries(bench_${b} PRIVATE travd_pipeline benchmark::benchmark travd_warnings)
  target_include_directories(bench_${b} PRIVATE ${PROJECT_SOURCE_DIR}/bench ${PROJECT_SOURCE_DIR}/tools)
endforeach()

# Depth odometry on real Kinect frames (TUM fr1_xyz; skips when absent).
add_executable(bench_odometry bench_odometry.cpp)
target_link_libraries(bench_odometry PRIVATE travd_odometry travd_normals travd_acquire benchmark::benchmark
                      travd_warnings)
target_compile_definitions(bench_odometry PRIVATE TRAVD_TUM_FR1_XYZ_DIR="${TRAVD_TUM_FR1_XYZ_DIR}")
