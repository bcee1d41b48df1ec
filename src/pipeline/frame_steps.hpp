// The per-frame method as its steps, in the one order they run:
//
//   1. NormalsStep  depth image -> camera-frame points and normals (III-B)
//   2. the pose     camera_to_map from the caller: ground truth, odometry,
//                   gravity (not a step here: where it comes from is the
//                   caller's choice)
//   3. LabelStep    points + normals + pose -> sparse grid (III-C) -> drop
//                   edges and truncated columns -> column labels (III-D..F)
//   4. fuse_step    labels -> the Bayes map (III-G)
//
// Purpose: one definition of what a frame goes through. Engine runs the
// steps one after the other on one thread (`travd replay`, `travd label`);
// the daemon runs step 1 on its normals thread, 3 on its label thread and 4
// on its fuse thread. Neither re-implements a step, so they cannot drift
// apart (tests/daemon checks that a fast replay through the daemon gives the
// replay's map cell for cell).
//
// Contract: no I/O, no clock, no threads. Each step owns its buffers, sized in
// its constructor for the intrinsics it is given; run() does not allocate
// once warm. One step object per thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "fuse/traversability_map.hpp"
#include "label/drop_edges.hpp"
#include "label/labeller.hpp"
#include "normals/normals.hpp"

namespace travd {

struct EngineConfig {
  NormalsConfig normals;
  GridConfig grid;
  LabelConfig label;
  FuseConfig fuse;
};

struct FrameStats {
  std::size_t valid_points = 0;   // points that went into the grid
  std::size_t valid_normals = 0;
  std::size_t columns = 0;
  std::size_t non_traversable_columns = 0;
};

// The sub-steps of a frame after its normals, in their order. A caller that
// wants to know where a frame's time goes (`travd bench`) passes an observer;
// the steps call it as each finishes, so the timing lives in the caller (the
// steps keep no clock) and the order is still defined here alone.
enum class FrameStep : std::uint8_t { kGrid, kRules, kLabel, kFuse };
class FrameStepObserver {
 public:
  virtual void step_done(FrameStep step) = 0;

 protected:
  ~FrameStepObserver() = default;
};

// A frame's x-y footprint within the sensor range, in grid columns, with
// margin: what the grid, the labeller and a frame's labels are sized for.
std::size_t max_columns_per_frame(const NormalsConfig& normals, const GridConfig& grid);

class NormalsStep {
 public:
  // Throws std::invalid_argument as NormalEstimator does.
  NormalsStep(const NormalsConfig& config, const Intrinsics& intrinsics, NormalsPath path = NormalsPath::kSimd);
  void run(const DepthImage& depth, NormalImage& out) { estimator_.compute(depth, out); }
  [[nodiscard]] const char* kernel_name() const { return estimator_.kernel_name(); }

 private:
  NormalEstimator estimator_;
};

class LabelStep {
 public:
  LabelStep(const EngineConfig& config, const Intrinsics& intrinsics);
  // Labels one frame whose points and normals are `normals`, seen from
  // camera_to_map (rigid, into a gravity-aligned map frame, z up). observer,
  // when given, hears kGrid, kRules and kLabel as each finishes.
  FrameStats run(const NormalImage& normals, const CameraToMap& camera_to_map, FrameLabels& out,
                 FrameStepObserver* observer = nullptr);
  [[nodiscard]] const SparseGrid& grid() const { return grid_; }
  [[nodiscard]] const LabelConfig& config() const { return labeller_.config(); }

 private:
  SparseGrid grid_;
  Labeller labeller_;
  std::vector<DropEdge> drops_;
  std::vector<TruncatedColumn> truncated_;
  double drop_jump_m_at_1m_;
  double max_step_m_;
  double focal_y_px_;  // the grid's footprint skip counts image rows
};

// The fused map as the method configures it (Engine and the daemon's fuse
// thread both make theirs here): the fuse config, the grid's cell, the
// labeller's step limits for the height rules, scratch for one frame.
TraversabilityMap make_map(const EngineConfig& config);

inline void fuse_step(TraversabilityMap& map, const FrameLabels& labels) { map.integrate(labels); }

}  // namespace travd
