// One cell of the fused map, and the robust running estimate of its height.
//
// Purpose: besides the Bayes filter's log-odds (traversability_map.hpp), each
// cell carries the height of the surface the robot would stand on there (the
// highest *kept* cell of its column, as the labeller reports it in
// ColumnLabel::height_m), fused over every frame that saw the column whole.
// The fused heights let the step rule compare cells that no single frame
// held together (traversability_map.hpp, "height rules").
//
// The estimate is a bounded-influence running location (a Huber M-estimate
// updated online): each sample's residual r = z - height_m is clipped to
// +-c, c = max(3 * spread, kHeightClipFloorM), before it moves the estimate
// by 1/min(n + 1, kHeightWindow) of it. So one flying pixel or one frame that
// saw only a table top moves the height by at most c / (n + 1), unlike the
// last value or a plain mean, and after kHeightWindow samples the estimate
// forgets old ones geometrically, so a changed world is followed. spread is
// the running mean absolute residual (clipped the same way): the typical
// disagreement between frames, in mm.
//
// Contract: pure, no allocation. Memory per cell is fixed (16 bytes).
#pragma once

#include <cstdint>

namespace travd {

// Residuals are never clipped tighter than this (the noise of one 4 cm cell
// of Kinect points at a few metres is ~1-2 cm).
inline constexpr float kHeightClipFloorM = 0.02f;
// Samples after which the estimate's step stops shrinking (frames).
inline constexpr std::uint8_t kHeightWindow = 16;

enum MapCellFlag : std::uint8_t {
  kCellFusedStep = 1u << 0,  // fused height differs by > max_step_m from a fused neighbour
};

struct MapCell {
  float log_odds = 0.0f;          // of non-traversable (the Bayes filter)
  float height_m = 0.0f;          // fused robust height of the kept surface (map z); valid if height_samples > 0
  std::uint32_t observations = 0; // frames that saw the column (conclusive or not)
  std::uint16_t spread_mm = 0;    // running mean absolute residual of the height samples
  std::uint8_t height_samples = 0;  // saturates at 255
  std::uint8_t flags = 0;           // MapCellFlag
};

// Folds one height sample (metres, finite) into cell's estimate.
void add_height_sample(MapCell& cell, float z_m);

}  // namespace travd
