// The simulator's built-in test scenes, each with the drive that observes it.
//
//   lab       the paper's test course (Fig. 3): a 5 cm step (climbable) and a
//             15 cm step (not), a connected 8 deg + 25 deg ramp pair, and a run
//             of steps of 3, 7, 11, 15 cm, on both sides of a free lane.
//   niche     a low overhang (0.35 m clearance: a 0.5 m robot cannot enter),
//             the ceiling of a recess over a bench in a wall, and a high one
//             (a table top 0.8 m above the floor: it can).
//   catacomb  the demo: a 1.6 m corridor with rough walls; the robot drives on
//             a raised section that ends in a 12 cm step down, beyond which a
//             ramp leads to a landing and a low niche (0.42 m clearance over a
//             bench) opens in the left wall.
//   random    a seeded random scene and turning drive (random_scene.hpp);
//             layout_seed picks it, the fixed scenes ignore it.
// Overhangs lower than the robot have their underside above the camera, the
// only way the daemon can see them (see scenes.cpp).
//
// Contract: the geometry never depends on the noise seed; a random scene's
// is a function of layout_seed alone.
// Unknown names throw InputError naming the option.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sim/scene.hpp"
#include "sim/trajectory.hpp"

namespace travd::sim {

struct SceneSetup {
  Scene scene;
  TrajectoryConfig trajectory;  // rate, speed and camera mount are overridable defaults
  int default_frames = 250;
  std::string description;
};

std::vector<std::string> scene_names();
SceneSetup make_scene(const std::string& name, std::uint64_t layout_seed = 1);

}  // namespace travd::sim
