# One warning policy and one way to declare a stage library, so every target is
# built the same way and dependencies stay explicit (and only point downward).

option(TRAVD_WERROR "Treat warnings as errors (CI)" OFF)
set(TRAVD_SANITIZE "" CACHE STRING "Sanitizers: '', 'address,undefined' or 'thread'")

add_library(travd_warnings INTERFACE)
target_compile_options(travd_warnings INTERFACE
  -Wall -Wextra -Wconversion -Wpedantic -Wshadow -Wnon-virtual-dtor
  $<$<BOOL:${TRAVD_WERROR}>:-Werror>)

if(TRAVD_SANITIZE)
  add_compile_options(-fsanitize=${TRAVD_SANITIZE} -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=${TRAVD_SANITIZE})
  if(TRAVD_SANITIZE MATCHES "undefined")
    add_compile_options(-fno-sanitize-recover=undefined)
  endif()
  if(TRAVD_SANITIZE MATCHES "thread")
    # TSan does not model stand-alone fences; the shm seqlock needs one (a
    # release fence after the odd sequence store, for weakly ordered CPUs).
    # Its cross-process torn-read test is what checks that protocol.
    add_compile_options(-Wno-tsan)
  endif()
endif()

# travd_stage(NAME SOURCES... DEPS ...): a static library for one pipeline stage.
function(travd_stage name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(travd_${name} STATIC ${ARG_SOURCES})
  target_include_directories(travd_${name} PUBLIC ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(travd_${name} PUBLIC ${ARG_DEPS} PRIVATE travd_warnings)
  target_compile_features(travd_${name} PUBLIC cxx_std_20)
endfunction()

# travd_test(NAME SOURCES... DEPS ...): a Catch2 executable registered with ctest.
function(travd_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(test_${name} ${ARG_SOURCES})
  target_link_libraries(test_${name} PRIVATE travd_catch_main ${ARG_DEPS} travd_warnings)
  target_include_directories(test_${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  if(NOT ARG_LABELS)
    set(ARG_LABELS unit)
  endif()
  catch_discover_tests(test_${name}
    WORKING_DIRECTORY ${PROJECT_BINARY_DIR}
    PROPERTIES LABELS "${ARG_LABELS}"
    EXTRA_ARGS --warn NoAssertions)
endfunction()
