# One benchmark executable per stage plus the whole frame; see README "Benchmarks".
foreach(b normals grid frame)
  add_executable(bench_${b} bench_${b}.cpp)
  target_link_libraries(bench_${b} PRIVATE travd_pipeline benchmark::benchmark travd_warnings)
  target_include_directories(bench_${b} PRIVATE ${PROJECT_SOURCE_DIR}/bench ${PROJECT_SOURCE_DIR}/tools)
endforeach()
