# travd-shm-read: inspects the shared-memory map. Written in C99 against the
# public header only, which also proves that header compiles as C (its static
# asserts then run in C as well as in the C++ writer and tests).
enable_language(C)
add_executable(travd-shm-read travd_shm_read.c)
set_target_properties(travd-shm-read PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_include_directories(travd-shm-read PRIVATE ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(travd-shm-read PRIVATE rt travd_version)
# travd_warnings carries C++-only flags (-Wnon-virtual-dtor), so the C tool
# states the same policy itself.
target_compile_options(travd-shm-read PRIVATE -Wall -Wextra -Wconversion -Wpedantic -Wshadow
  $<$<BOOL:${TRAVD_WERROR}>:-Werror>)
