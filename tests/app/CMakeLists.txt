# The travd command on good and bad input: exit codes and messages that name
# the file and line. Label "replay" so the sanitizer build runs it too.
add_test(NAME app_commands_good_and_bad_input
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/commands.sh $<TARGET_FILE:travd-sim> $<TARGET_FILE:travd>
                 ${CMAKE_CURRENT_BINARY_DIR}/work ${PROJECT_SOURCE_DIR}/config)
set_tests_properties(app_commands_good_and_bad_input PROPERTIES LABELS replay TIMEOUT 600)

# travd bench on a simulated and a real frame (the real one skipped when
# ../shared is absent), and its errors.
add_test(NAME app_bench_command
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bench.sh $<TARGET_FILE:travd-sim> $<TARGET_FILE:travd>
                 ${CMAKE_CURRENT_BINARY_DIR}/bench-work ${TRAVD_TUM_FR1_XYZ_DIR})
set_tests_properties(app_bench_command PROPERTIES LABELS replay TIMEOUT 600)

# One version everywhere: every installed program's --version (and --help,
# what its manual page is made of) and the daemon's first log line.
set(installed_tools ${TRAVD_INSTALLED_PROGRAMS})
list(REMOVE_ITEM installed_tools travd)
list(TRANSFORM installed_tools REPLACE "^(.+)$" "$<TARGET_FILE:\\1>")
add_test(NAME app_version_everywhere
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/version.sh ${PROJECT_VERSION} ${CMAKE_CURRENT_BINARY_DIR}/version_work
                 $<TARGET_FILE:travd> ${installed_tools})
set_tests_properties(app_version_everywhere PROPERTIES LABELS replay TIMEOUT 60)

# replay --frames-out and the final map.png, read back pixel by pixel.
travd_test(frames_out SOURCES test_frames_out.cpp DEPS travd_io LABELS replay)
target_compile_definitions(test_frames_out PRIVATE TRAVD_TEST_TRAVD="$<TARGET_FILE:travd>"
                                                   TRAVD_TEST_SIM="$<TARGET_FILE:travd-sim>")
add_dependencies(test_frames_out travd travd-sim)
