#include "sim/scenes.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/angles.hpp"
#include "core/error.hpp"
#include "sim/random.hpp"
#include "sim/random_scene.hpp"

namespace travd::sim {
namespace {

Box box(double x0, double y0, double z0, double x1, double y1, double z1) {
  return Box{Eigen::Vector3d(x0, y0, z0), Eigen::Vector3d(x1, y1, z1)};
}

Ramp ramp_x(double x0, double y0, double x1, double y1, double h0, double h1) {
  return Ramp{Eigen::Vector2d(x0, y0), Eigen::Vector2d(x1, y1), h0, h1, RampAxis::kX};
}

double rise_m(double length_m, double angle_deg) { return length_m * std::tan(travd::radians_from_degrees(angle_deg)); }

// The robot drives along +x from the origin through a lane |y| < 0.35 m; the
// objects sit either side of it, first seen about 4 m ahead and left behind
// at about 0.7 m as they leave the field of view.
SceneSetup lab() {
  SceneSetup s;
  s.scene.name = "lab";
  s.description = "lab: 5 and 15 cm steps, 8+25 deg ramp pair, 3/7/11/15 cm step run";
  Scene& sc = s.scene;
  // Left of the lane: the two single steps.
  sc.boxes.push_back(box(1.50, 0.35, 0.0, 2.10, 0.95, 0.05));
  sc.boxes.push_back(box(2.50, 0.35, 0.0, 3.10, 0.95, 0.15));
  // Right: shallow ramp running straight into the steep one, ending in a drop.
  const double shallow_top_m = rise_m(0.60, 8.0);
  const double steep_top_m = shallow_top_m + rise_m(0.30, 25.0);
  sc.ramps.push_back(ramp_x(1.50, -0.95, 2.10, -0.35, 0.0, shallow_top_m));
  sc.ramps.push_back(ramp_x(2.10, -0.95, 2.40, -0.35, shallow_top_m, steep_top_m));
  // Right, further on: adjacent steps growing by 4 cm each.
  const double heights_m[] = {0.03, 0.07, 0.11, 0.15};
  for (int i = 0; i < 4; ++i) {
    const double x0 = 2.80 + 0.30 * i;
    sc.boxes.push_back(box(x0, -0.95, 0.0, x0 + 0.30, -0.35, heights_m[i]));
  }
  s.default_frames = 250;
  return s;
}

// The daemon can only tell an overhang from a platform when it sees the
// overhang's underside, i.e. when the underside is above the camera (0.55 m);
// a 0.35 m high recess at floor level would show the camera nothing but floor
// inside (and a thin shelf's top would look like a flat platform). So the low
// overhang is the ceiling of a recess whose floor is a 0.25 m bench, as burial
// niches are: 0.35 m clearance with the underside at 0.60 m, visible from the
// lane. The table top, 0.80 m above the floor, is only in view from more than
// ~3.2 m away, so the drive starts 1.5 m further back than in the lab.
SceneSetup niche() {
  SceneSetup s;
  s.scene.name = "niche";
  s.description = "niche: recess in a wall, bench 0.25 m, clearance 0.35 m (too low); table top at 0.8 m (passable)";
  Scene& sc = s.scene;
  constexpr double kNicheX0 = 2.0, kNicheX1 = 2.8;
  constexpr double kWallFrontY = 0.45, kRecessBackY = 1.10, kWallBackY = 1.30, kWallTopZ = 1.20;
  constexpr double kBenchZ = 0.25, kCeilingZ = kBenchZ + 0.35;
  sc.boxes.push_back(box(1.2, kWallFrontY, 0.0, kNicheX0, kWallBackY, kWallTopZ));
  sc.boxes.push_back(box(kNicheX1, kWallFrontY, 0.0, 3.6, kWallBackY, kWallTopZ));
  sc.boxes.push_back(box(kNicheX0, kRecessBackY, 0.0, kNicheX1, kWallBackY, kCeilingZ));  // back of the recess
  sc.boxes.push_back(box(kNicheX0, kWallFrontY, 0.0, kNicheX1, kRecessBackY, kBenchZ));
  sc.overhangs.push_back(box(kNicheX0, kWallFrontY, kCeilingZ, kNicheX1, kWallBackY, kWallTopZ));
  sc.overhangs.push_back(box(1.8, -1.10, 0.80, 2.6, -0.30, 0.87));  // table top, right of the lane
  s.trajectory.start_xy_m = Eigen::Vector2d(-1.5, 0.0);
  s.default_frames = 250;
  return s;
}

SceneSetup catacomb() {
  SceneSetup s;
  s.scene.name = "catacomb";
  s.description = "catacomb: 1.6 m corridor, rough walls, 12 cm step down, ramp and landing, low niche over a bench";
  Scene& sc = s.scene;
  constexpr double kHalfWidthM = 0.80;
  constexpr double kWallBackM = 1.60;  // walls are thick enough to close the niche
  constexpr double kSegmentM = 0.25;
  constexpr double kNicheX0 = 2.00, kNicheX1 = 2.75;
  // Fixed roughness, independent of the noise seed.
  SimRandom rough(0x5EEDCA7AC0ULL);
  for (int i = 0; i < 32; ++i) {
    const double x0 = -2.0 + kSegmentM * i;
    const double x1 = x0 + kSegmentM;
    for (const double side : {1.0, -1.0}) {
      const double protrusion_m = 0.06 * rough.uniform01();
      const double height_m = 1.5 + 0.5 * rough.uniform01();
      if (side > 0.0 && x0 >= kNicheX0 - 1e-9 && x1 <= kNicheX1 + 1e-9) continue;
      const double inner = side * (kHalfWidthM - protrusion_m);
      const double outer = side * kWallBackM;
      sc.boxes.push_back(box(x0, std::min(inner, outer), 0.0, x1, std::max(inner, outer), height_m));
    }
  }
  // The niche: a recess 0.6 m deep over a 0.30 m bench with 0.42 m clearance
  // (too low to enter); its ceiling is above the camera so it can be seen
  // (see niche() for why).
  constexpr double kBenchZ = 0.30, kCeilingZ = kBenchZ + 0.42;
  sc.boxes.push_back(box(kNicheX0, 1.40, 0.0, kNicheX1, kWallBackM, 2.0));
  sc.boxes.push_back(box(kNicheX0, kHalfWidthM, 0.0, kNicheX1, 1.40, kBenchZ));
  sc.overhangs.push_back(box(kNicheX0, kHalfWidthM, kCeilingZ, kNicheX1, 1.40, 2.0));
  // The raised section the robot starts on, ending in a 12 cm step down.
  sc.boxes.push_back(box(-2.0, -kWallBackM, 0.0, 1.20, kWallBackM, 0.12));
  // Ramp (10 deg) to a landing on the right half of the corridor.
  const double landing_m = rise_m(1.0, 10.0);
  sc.ramps.push_back(ramp_x(2.20, -1.0, 3.20, 0.0, 0.0, landing_m));
  sc.boxes.push_back(box(3.20, -1.0, 0.0, 4.00, 0.0, landing_m));

  s.trajectory.start_xy_m = Eigen::Vector2d(-1.6, 0.0);
  s.trajectory.ground_z_m = 0.12;
  s.default_frames = 240;  // stops 0.4 m before the step down
  return s;
}

}  // namespace

std::vector<std::string> scene_names() { return {"lab", "niche", "catacomb", "random"}; }

SceneSetup make_scene(const std::string& name, std::uint64_t layout_seed) {
  if (name == "lab") return lab();
  if (name == "niche") return niche();
  if (name == "catacomb") return catacomb();
  if (name == "random") return make_random_scene(layout_seed).setup;
  throw InputError("--scene", "unknown scene '" + name + "' (lab, niche, catacomb, random)");
}

}  // namespace travd::sim
