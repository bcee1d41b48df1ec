// The object builders of the random scene generator (random_scene.hpp lists
// the kinds and their sizes). Internal to the simulator.
//
// Contract: build_object draws the object's dimensions from rng and lays it
// out in an axis-aligned local frame whose u axis points away from the drive
// (u = 0 is the edge nearest to it) and whose v axis runs across; the result
// is in world coordinates. Boxes stand on the floor (z = 0) and reach up to
// their top, so their union with the slab is the intended shape.
#pragma once

#include <vector>

#include "sim/random.hpp"
#include "sim/random_scene.hpp"

namespace travd::sim {

struct ObjectFrame {
  Eigen::Vector2d anchor_m = Eigen::Vector2d::Zero();  // middle of the near edge
  int axis = 0;                                          // world axis of u: 0 = x, 1 = y
  double sign = 1.0;                                     // u runs along +axis or -axis

  // World footprint of the local rectangle [u0, u1] x [v0, v1].
  void rect(double u0, double u1, double v0, double v1, Eigen::Vector2d& min_m, Eigen::Vector2d& max_m) const;
  [[nodiscard]] Box box(double u0, double u1, double v0, double v1, double z0, double z1) const;
};

struct ObjectContext {
  double base_z_m = 0.0;            // slab top
  double camera_above_base_m = 0.0;  // the camera's height above the slab
};

struct BuiltObject {
  PlacedObject placed;
  std::vector<Box> boxes;
  std::vector<Ramp> ramps;
  std::vector<Box> overhangs;
  std::vector<PlacedObject> holes;  // footprints cut out of the slab
};

BuiltObject build_object(ObjectKind kind, const ObjectFrame& frame, const ObjectContext& context, SimRandom& rng);

}  // namespace travd::sim
