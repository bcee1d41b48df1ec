# End-to-end: simulate a scene, replay it through the travd binary, score the
# map against the scene's ground truth with the issue's accuracy bar and
# within a margin of the scene's row of README's accuracy table.
set(E2E ${CMAKE_CURRENT_SOURCE_DIR}/accuracy.sh)
set(README ${PROJECT_SOURCE_DIR}/README.md)
foreach(scene lab niche catacomb)
  add_test(NAME e2e_accuracy_${scene}_640
           COMMAND ${E2E} $<TARGET_FILE:travd-sim> $<TARGET_FILE:travd> ${scene} 640 480
                   ${CMAKE_CURRENT_BINARY_DIR}/${scene}_640 ${README} ${scene})
  set_tests_properties(e2e_accuracy_${scene}_640 PROPERTIES LABELS e2e TIMEOUT 900)
endforeach()
add_test(NAME e2e_accuracy_lab_320
         COMMAND ${E2E} $<TARGET_FILE:travd-sim> $<TARGET_FILE:travd> lab 320 240 ${CMAKE_CURRENT_BINARY_DIR}/lab_320
                 ${README} "lab, 320×240")
set_tests_properties(e2e_accuracy_lab_320 PROPERTIES LABELS e2e TIMEOUT 900)

# Issue 9: the first three rows of the 20-scene report (README; run by hand,
# not in ctest), 320x240, 150 frames each. Limits: the figures measured on
# them (2026-12-18, with both sides of the shadow-edge rule: mean / worst wrong 1.27 / 1.75 %,
# unknown 9.50 / 11.08 %, obstacles called traversable 8.91 / 12.32 %, and with the normals'
# 2x2 lattice too 1.27 / 1.75, 9.51 / 11.08, 8.95 / 12.32; with its near side only
# 1.30 / 1.76, 8.46 / 10.21, 9.72 / 12.43; before the rule 1.41 / 2.01, 8.29 / 9.99,
# 11.91 / 16.28) plus the margins of accuracy.sh (0.3, 0.5 points; 1 point for the obstacles,
# ~10 cells a scene).
add_test(NAME e2e_random_scenes_320
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/random_scenes.sh $<TARGET_FILE:travd-sim> $<TARGET_FILE:travd>
                 ${CMAKE_CURRENT_BINARY_DIR}/random_320 --seeds 1-3 --size 320x240 --frames 150
                 --max-mean-wrong 1.57 --max-worst-wrong 2.05 --max-mean-unknown 10.00 --max-worst-unknown 11.58
                 --max-mean-ft-obstacles 9.91 --max-worst-ft-obstacles 13.32)
set_tests_properties(e2e_random_scenes_320 PROPERTIES LABELS e2e TIMEOUT 900)

# Issue 8: the map from travd's own poses refining a poor wheel-odometry
# prior against the map from the ground-truth poses, every fixed scene.
foreach(scene lab niche catacomb)
  add_test(NAME e2e_odometry_map_${scene}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/odometry_map.sh $<TARGET_FILE:travd-sim> $<TARGET_FILE:travd> ${scene}
                   ${CMAKE_CURRENT_BINARY_DIR}/odometry_${scene})
  set_tests_properties(e2e_odometry_map_${scene} PROPERTIES LABELS e2e TIMEOUT 900)
endforeach()
