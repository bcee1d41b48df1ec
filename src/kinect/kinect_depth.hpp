// Kinect v1 raw 11-bit disparity <-> depth in metres, and the 2048-entry
// lookup table the live source converts every pixel through.
//
// Model (the widely used fit for the Kinect v1 depth camera):
//   z_m = 1 / (raw * kRawScale + kRawOffset),   raw in [0, kRawInvalid)
// raw == kRawInvalid (2047) is the driver's "no reading". raw >= ~1085 lies at
// or beyond the fit's pole (no finite positive depth) and is invalid too.
//
// Contract: header-only, no state, no allocation. Invalid depth is 0 (the
// DepthImage convention). These live in travd::kinect so that tools/sim can
// adopt them (replacing its own copies in namespace travd) without a clash.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

namespace travd::kinect {

inline constexpr double kRawScale = -0.0030711016;
inline constexpr double kRawOffset = 3.3309495161;
inline constexpr int kRawInvalid = 2047;  // valid raw values are 0 .. 2046
inline constexpr std::size_t kDepthTableSize = 2048;

using DepthTable = std::array<float, kDepthTableSize>;

// Depth of a raw disparity in metres; 0 when raw is outside [0, 2047) or has no
// finite positive depth.
inline double raw_to_metres(int raw) {
  if (raw < 0 || raw >= kRawInvalid) return 0.0;
  const double inverse_depth_per_m = static_cast<double>(raw) * kRawScale + kRawOffset;
  return inverse_depth_per_m > 0.0 ? 1.0 / inverse_depth_per_m : 0.0;
}

// Nearest raw disparity of a depth in metres; -1 when no raw in [0, 2047)
// represents it (non-positive, non-finite, nearer than raw 0 or beyond the pole).
inline int metres_to_raw(double depth_m) {
  if (!(depth_m > 0.0) || !std::isfinite(depth_m)) return -1;
  const double raw = std::nearbyint((1.0 / depth_m - kRawOffset) / kRawScale);
  if (!(raw >= 0.0) || raw >= static_cast<double>(kRawInvalid)) return -1;
  return static_cast<int>(raw);
}

// Table indexed by raw value: metres, or 0 for invalid raws and for depths
// outside [min_depth_m, max_depth_m] (the far end of the fit is too coarse to
// be useful: one raw step is ~0.3 m at 8 m).
inline DepthTable make_depth_table(double min_depth_m, double max_depth_m) {
  DepthTable table{};
  for (std::size_t raw = 0; raw < kDepthTableSize; ++raw) {
    const double z_m = raw_to_metres(static_cast<int>(raw));
    table[raw] = (z_m > 0.0 && z_m >= min_depth_m && z_m <= max_depth_m) ? static_cast<float>(z_m)
                                                                          : 0.0f;
  }
  return table;
}

// Raw values above 2047 (a corrupt frame) map to the invalid entry rather than
// reading past the table.
inline float lookup_depth_m(const DepthTable& table, std::uint16_t raw) {
  return table[raw < kDepthTableSize ? raw : static_cast<std::size_t>(kRawInvalid)];
}

}  // namespace travd::kinect
