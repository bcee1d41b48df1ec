// Drop edges: steps down that a single depth image cannot show in the grid.
//
// Why: the step rule compares cells within step_radius_m, but where the
// ground falls away (the far edge of a box top, a step down ahead of the
// robot) the lower level next to the edge lies in the edge's own occlusion
// shadow, so no frame ever holds both levels within step_radius_m and the edge
// looks safe. It is the most dangerous error the method can make. In the
// image, though, the drop is plain: a depth discontinuity whose far side lies
// lower, in the map frame, than its near side by more than max_step_m.
//
// find_drop_edges() finds such pixel pairs; the labeller then applies the step
// rule as if the lower level began half a cell beyond the near pixel, which is
// the closest the hidden ground can be. This goes beyond the paper (its Eq. 7
// only sees what the grid holds) and is switched by LabelConfig::detect_drops.
//
// Contract: pure, no allocation once out has capacity (reserve it to the
// pixel count); duplicates are merged per column.
#pragma once

#include <cstdint>
#include <vector>

#include "core/types.hpp"

namespace travd {

struct DropEdge {
  std::int32_t ix = 0, iy = 0;  // the column just beyond the near pixel, towards the drop
  float near_z_m = 0.0f;        // map height of the near (upper) side
  float low_z_m = 0.0f;         // map height of the far (lower) side: an upper bound on the hidden ground
};

// A column the frame saw only in part: it holds a pixel on the image border,
// so what lies beyond it is unseen (a wall cut off by the edge of the image
// shows only its foot), and "no step found" near it is no evidence of safety.
// Without this, the last close frames of a cell leaving the view, which carry
// the strongest evidence of Eq. 13, call the floor beside a wall traversable.
struct TruncatedColumn {
  std::int32_t ix = 0, iy = 0;
  // false: cut by the border (its own top may lie beyond the image); true: a
  // column on either side of a shadow (find_drop_edges), seen whole, only
  // its surroundings are not.
  bool seen_whole = false;
};

// How find_drop_edges() visits the pixel pairs; all give the same output
// (tests/label/test_drop_edges.cpp). kScreened: a branch-free screen flags
// the pairs the test could act on (label/drop_edges_screen.hpp; AVX2 when
// the CPU has it), the default; kScreenedScalar: the screen's scalar
// reference; kEveryPair: the test on every pair, the reference.
enum class DropScanPath : std::uint8_t { kScreened, kScreenedScalar, kEveryPair };

// jump_m_at_1m: depth discontinuity threshold, times z^2 (as NormalsConfig).
//
// Shadow edges (when shadows is given), found in the same pass, the other
// place where "no step found" is no evidence: an interior pixel nearer than
// shadow_max_range_m whose 4-neighbour returned nothing, or lies beyond a
// depth jump and lower in the map, is the near side of a shadow; what lies
// just beyond it is unseen. The ray past the far edge of a counter top or a
// wall top descends a few degrees and returns nothing within range, and past
// the near rim of a narrow ditch it meets the far wall less than max_step_m
// lower, so neither is a drop (docs/accuracy-diagnosis.md). The far pixel of
// such a jump (nearer than shadow_max_range_m too) is the shadow's far side:
// the ground just before it is unseen as well -- the far rim of a ditch
// whose bottom no ray reached, the lower landing at the foot of a riser.
// Their columns are appended to *shadows as seen_whole entries, which is then
// deduplicated (a border entry wins); call find_truncated_columns() first.
void find_drop_edges(const NormalImage& image, const CameraToMap& camera_to_map, double cell_m, double max_step_m,
                     double jump_m_at_1m, std::vector<DropEdge>& out, std::vector<TruncatedColumn>* shadows = nullptr,
                     double shadow_max_range_m = 0.0, DropScanPath path = DropScanPath::kScreened);

// Columns of the image's border pixels, deduplicated.
void find_truncated_columns(const NormalImage& image, const CameraToMap& camera_to_map, double cell_m,
                            std::vector<TruncatedColumn>& out);

}  // namespace travd
