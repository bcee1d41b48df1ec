# End-to-end: simulate a scene, replay it through the travd binary, score the
# map against the scene's ground truth with the issue's accuracy bar.
set(E2E ${CMAKE_CURRENT_SOURCE_DIR}/accuracy.sh)
foreach(scene lab niche catacomb)
  add_test(NAME e2e_accuracy_${scene}_640
           COMMAND ${E2E} $<TARGET_FILE:travd-sim> $<TARGET_FILE:travd> ${scene} 640 480
                   ${CMAKE_CURRENT_BINARY_DIR}/${scene}_640)
  set_tests_properties(e2e_accuracy_${scene}_640 PROPERTIES LABELS e2e TIMEOUT 900)
endforeach()
add_test(NAME e2e_accuracy_lab_320
         COMMAND ${E2E} $<TARGET_FILE:travd-sim> $<TARGET_FILE:travd> lab 320 240 ${CMAKE_CURRENT_BINARY_DIR}/lab_320)
set_tests_properties(e2e_accuracy_lab_320 PROPERTIES LABELS e2e TIMEOUT 900)

# Issue 8: the map from travd's own poses refining a poor wheel-odometry
# prior against the map from the ground-truth poses, every fixed scene.
foreach(scene lab niche catacomb)
  add_test(NAME e2e_odometry_map_${scene}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/odometry_map.sh $<TARGET_FILE:travd-sim> $<TARGET_FILE:travd> ${scene}
                   ${CMAKE_CURRENT_BINARY_DIR}/odometry_${scene})
  set_tests_properties(e2e_odometry_map_${scene} PROPERTIES LABELS e2e TIMEOUT 900)
endforeach()
