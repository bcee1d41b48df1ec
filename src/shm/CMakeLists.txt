# Shared-memory map output for the motion controller. The public layout lives
# in include/travd/travd_shm.h (C99) so controllers can use it without travd.
travd_stage(shm SOURCES shm_map.cpp DEPS travd_fuse rt travd_version)
target_include_directories(travd_shm PUBLIC ${PROJECT_SOURCE_DIR}/include)
