# Depth-camera simulator: test scenes with ground truth (see tools/sim/*.hpp).
# Headers are included as "sim/..." (tools/ is on the include path).
add_library(travd_sim STATIC
  scene.cpp raycast.cpp trajectory.cpp renderer.cpp tum_writer.cpp ground_truth.cpp scenes.cpp simulation.cpp
  wheel_odometry.cpp random_scene.cpp random_objects.cpp)
target_include_directories(travd_sim PUBLIC ${PROJECT_SOURCE_DIR}/tools)
target_link_libraries(travd_sim PUBLIC travd_label travd_io PRIVATE travd_eval travd_warnings)
target_compile_features(travd_sim PUBLIC cxx_std_20)

add_executable(travd-sim main.cpp)
target_link_libraries(travd-sim PRIVATE travd_sim CLI11::CLI11 travd_warnings)
