# libFuzzer targets (TRAVD_FUZZ=ON, clang only; README "Fuzzing"). Each
# target gets two tests, label "fuzz", both through run.sh:
#   fuzz_<target>_corpus  replays every checked-in input once (the seeds and
#                         the crashes found earlier: a regression fails here)
#   fuzz_<target>         fuzzes for TRAVD_FUZZ_SECONDS from those inputs
set(TRAVD_FUZZ_SECONDS 10 CACHE STRING "Seconds each fuzz target runs in the suite")

# travd_fuzz(NAME SOURCES src/... [SOURCES_OF travd_STAGE...] LIBS ...):
# fuzz_NAME from its harness and exactly the travd sources it links against
# (their closure, found with nm), not the stage libraries: those would build
# most of src/ (the config library pulls in the pipeline, odometry and every
# output) and the fuzz stage must stay within its few minutes on two cores.
# SOURCES_OF takes a small stage library's own source list (not a copy of
# it) with each file's own compile options (an AVX2 kernel's -mavx2), so a
# file added to that stage cannot leave a fuzz target unlinked.
function(travd_fuzz name)
  cmake_parse_arguments(ARG "" "" "SOURCES;SOURCES_OF;LIBS" ${ARGN})
  list(TRANSFORM ARG_SOURCES PREPEND ${PROJECT_SOURCE_DIR}/)
  foreach(stage IN LISTS ARG_SOURCES_OF)
    get_target_property(stage_sources ${stage} SOURCES)
    get_target_property(stage_dir ${stage} SOURCE_DIR)
    list(TRANSFORM stage_sources PREPEND ${stage_dir}/ REGEX "^[^/]")
    list(APPEND ARG_SOURCES ${stage_sources})
  endforeach()
  add_executable(fuzz_${name} fuzz_${name}.cpp ${ARG_SOURCES})
  target_include_directories(fuzz_${name} PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/include)
  target_link_libraries(fuzz_${name} PRIVATE Eigen3::Eigen ${ARG_LIBS} travd_warnings)
  target_compile_features(fuzz_${name} PRIVATE cxx_std_20)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  foreach(stage IN LISTS ARG_SOURCES_OF)
    get_target_property(stage_sources ${stage} SOURCES)
    get_target_property(stage_dir ${stage} SOURCE_DIR)
    foreach(source IN LISTS stage_sources)
      if(NOT IS_ABSOLUTE ${source})
        set(source ${stage_dir}/${source})
      endif()
      get_source_file_property(options ${source} DIRECTORY ${stage_dir} COMPILE_OPTIONS)
      if(options)
        set_source_files_properties(${source} TARGET_DIRECTORY fuzz_${name} PROPERTIES COMPILE_OPTIONS "${options}")
      endif()
    endforeach()
  endforeach()
  set(run ${CMAKE_CURRENT_SOURCE_DIR}/run.sh)
  add_test(NAME fuzz_${name}_corpus COMMAND ${run} --replay ${name})
  add_test(NAME fuzz_${name} COMMAND ${run} ${name} ${TRAVD_FUZZ_SECONDS})
  set_tests_properties(fuzz_${name}_corpus fuzz_${name} PROPERTIES LABELS fuzz
    ENVIRONMENT "TRAVD_FUZZ_BUILD_DIR=${PROJECT_BINARY_DIR}")
  # The replay first: a fuzz run that starts from a crashing input says less.
  set_tests_properties(fuzz_${name} PROPERTIES DEPENDS fuzz_${name}_corpus)
  list(APPEND TRAVD_FUZZ_TARGETS fuzz_${name})
  set(TRAVD_FUZZ_TARGETS ${TRAVD_FUZZ_TARGETS} PARENT_SCOPE)
endfunction()

pkg_check_modules(SOCKETCAN REQUIRED IMPORTED_TARGET libsocketcan)
travd_fuzz(can_frames SOURCES src/acquire/can_imu.cpp src/acquire/xsens_can.cpp LIBS PkgConfig::SOCKETCAN)
travd_fuzz(odometry_datagram SOURCES src/pose/odometry_datagram.cpp src/core/crc32.cpp)
travd_fuzz(map_reassembler SOURCES src/udp/map_reassembler.cpp src/udp/map_wire.cpp src/core/crc32.cpp
  SOURCES_OF travd_fuse)
travd_fuzz(status_request SOURCES src/status/status_server.cpp LIBS nlohmann_json::nlohmann_json)
# The config needs one validation function each of normals.cpp and
# shm_map.cpp, and what those files reference.
travd_fuzz(config SOURCES src/config/config.cpp src/config/config_table.cpp src/core/axis_permutation.cpp
  src/core/value_range.cpp
  src/shm/shm_map.cpp
  SOURCES_OF travd_fuse travd_normals
  LIBS tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json travd_version)
travd_fuzz(tum_sequence SOURCES src/acquire/tum_sequence.cpp src/io/png.cpp src/core/geometry.cpp LIBS PkgConfig::PNG)
travd_fuzz(fakenect_index SOURCES src/kinect/fakenect_dump.cpp LIBS ${CMAKE_DL_LIBS})
travd_fuzz(png SOURCES src/io/png.cpp LIBS PkgConfig::PNG)

# All targets at once (what scripts/test.sh builds):
#   cmake --build build/fuzz --target travd_fuzz_targets
add_custom_target(travd_fuzz_targets DEPENDS ${TRAVD_FUZZ_TARGETS})
