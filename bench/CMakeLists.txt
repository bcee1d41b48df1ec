# One benchmark executable per stage plus the whole frame; see README "Benchmarks".
foreach(b normals grid frame)
  add_executable(bench_${b} bench_${b}.cpp)
  target_link_libraries(bench_${b} PRIVATE travd_pipeline benchmark::benchmark travd_warnings)
  target_include_directories(bench_${b} PRIVATE ${PROJECT_SOURCE_DIR}/bench ${PROJECT_SOURCE_DIR}/tools)
endforeach()

# The map outputs' window walk, shm publish and UDP encode (README "Benchmarks").
add_executable(bench_publish bench_publish.cpp)
target_link_libraries(bench_publish PRIVATE travd_shm travd_udp benchmark::benchmark travd_warnings)
target_include_directories(bench_publish PRIVATE ${PROJECT_SOURCE_DIR}/src)

# Depth odometry on real Kinect frames (TUM fr1_xyz; skips when absent).
add_executable(bench_odometry bench_odometry.cpp)
target_link_libraries(bench_odometry PRIVATE travd_odometry travd_normals travd_acquire benchmark::benchmark
                      travd_warnings)
target_compile_definitions(bench_odometry PRIVATE TRAVD_TUM_FR1_XYZ_DIR="${TRAVD_TUM_FR1_XYZ_DIR}")

# PCL's IntegralImageNormalEstimation beside travd on the same real frames
# (issue 10). PCL is optional (libpcl-dev is large and only this benchmark
# uses it): without it the benchmark still builds, times travd alone and says
# that the anchor was skipped.
# Found by hand rather than find_package(PCL): Debian 12's PCLConfig.cmake
# loads VTK's config for every component, which fails hard (not QUIET) with
# "VTK::mpi ... MPI::MPI_C not found" unless MPI's CMake package is there too.
# The features and common libraries and their headers are all this needs.
find_path(TRAVD_PCL_INCLUDE_DIR pcl/features/integral_image_normal.h PATH_SUFFIXES pcl-1.13)
find_library(TRAVD_PCL_FEATURES_LIBRARY pcl_features)
find_library(TRAVD_PCL_SEARCH_LIBRARY pcl_search)  # the features' templates instantiate its search
find_library(TRAVD_PCL_COMMON_LIBRARY pcl_common)
add_executable(bench_pcl_anchor bench_pcl_anchor.cpp)
target_link_libraries(bench_pcl_anchor PRIVATE travd_pipeline travd_odometry travd_acquire travd_warnings)
target_include_directories(bench_pcl_anchor PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(bench_pcl_anchor PRIVATE TRAVD_TUM_FR1_XYZ_DIR="${TRAVD_TUM_FR1_XYZ_DIR}")
if(TRAVD_PCL_INCLUDE_DIR AND TRAVD_PCL_FEATURES_LIBRARY AND TRAVD_PCL_SEARCH_LIBRARY AND TRAVD_PCL_COMMON_LIBRARY)
  message(STATUS "bench_pcl_anchor: PCL 1.13 found (${TRAVD_PCL_INCLUDE_DIR}), the anchor is measured")
  target_include_directories(bench_pcl_anchor SYSTEM PRIVATE ${TRAVD_PCL_INCLUDE_DIR})
  target_link_libraries(bench_pcl_anchor PRIVATE ${TRAVD_PCL_FEATURES_LIBRARY} ${TRAVD_PCL_SEARCH_LIBRARY}
                        ${TRAVD_PCL_COMMON_LIBRARY})
  target_compile_definitions(bench_pcl_anchor PRIVATE TRAVD_HAVE_PCL=1)
else()
  message(STATUS "bench_pcl_anchor: PCL 1.13 not found (apt-get install libpcl-dev): the anchor will say skipped")
  target_compile_definitions(bench_pcl_anchor PRIVATE TRAVD_HAVE_PCL=0)
endif()

# A simulated sequence as a fakenect dump, for bench/daemon_latency.sh's live
# Kinect path (the writer the daemon's fakenect tests use).
add_executable(make_fakenect_dump make_fakenect_dump.cpp)
target_link_libraries(make_fakenect_dump PRIVATE travd_acquire travd_kinect travd_config travd_warnings)
target_include_directories(make_fakenect_dump PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/tests)
