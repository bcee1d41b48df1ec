# One source of truth for travd's version: project(VERSION) in the top-level
# CMakeLists.txt. This generates <build>/generated/travd_version.h (a C header:
# travd-shm-read is C) and the INTERFACE target travd_version that puts it on
# the include path. When the source tree is a git checkout and git is found at
# configure time, `git describe --always --dirty` is appended as the build's
# revision; otherwise (a release tarball, no git) the revision is empty and the
# version is the project version alone. The revision is what configure saw:
# re-run cmake to refresh it after new commits.
set(TRAVD_GIT_DESCRIBE "")
find_package(Git QUIET)
if(GIT_FOUND AND EXISTS "${PROJECT_SOURCE_DIR}/.git")
  execute_process(
    COMMAND "${GIT_EXECUTABLE}" -C "${PROJECT_SOURCE_DIR}" describe --always --dirty
    OUTPUT_VARIABLE TRAVD_GIT_DESCRIBE
    OUTPUT_STRIP_TRAILING_WHITESPACE
    ERROR_QUIET
    RESULT_VARIABLE travd_git_result)
  if(NOT travd_git_result EQUAL 0)
    set(TRAVD_GIT_DESCRIBE "")
  endif()
endif()
if(TRAVD_GIT_DESCRIBE STREQUAL "")
  set(TRAVD_VERSION_FULL "${PROJECT_VERSION}")
else()
  set(TRAVD_VERSION_FULL "${PROJECT_VERSION} (git ${TRAVD_GIT_DESCRIBE})")
endif()
configure_file("${PROJECT_SOURCE_DIR}/cmake/travd_version.h.in"
               "${PROJECT_BINARY_DIR}/generated/travd_version.h" @ONLY)
add_library(travd_version INTERFACE)
target_include_directories(travd_version INTERFACE "${PROJECT_BINARY_DIR}/generated")
message(STATUS "travd version ${TRAVD_VERSION_FULL}")
