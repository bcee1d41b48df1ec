// Ground-truth traversability of a simulated scene, "computed from the
// geometry by the same rules" as the daemon (paper IV-B).
//
// Every visible surface of the scene is sampled densely with its exact normal:
// the floor, and every face of every solid (tops, sides, ramp tops and ends,
// overhang bottoms and tops). A sample is dropped when it lies inside the scene
// just in front of its face (the floor under a box, the shared face of two
// touching steps, a platform's edge buried in a wall), so only the boundary of
// the union of the solids and the floor remains. The samples go through the
// daemon's own SparseGrid (build_map_frame) and Labeller with the given
// LabelConfig; the camera position is irrelevant and taken as the origin.
//
// Rasterisation keeps the columns the camera actually observed (CoverageMask)
// and marks the rest not evaluated.
//
// Contract: deterministic, no I/O. Face samples are moved 0.1 mm into their
// solid so a face lying exactly on a cell boundary belongs to the solid's cells
// (floor samples sit on a lattice offset by half the spacing and never do).
#pragma once

#include <vector>

#include "grid/sparse_grid.hpp"
#include "io/map_files.hpp"
#include "label/labeller.hpp"
#include "sim/renderer.hpp"
#include "sim/scene.hpp"

namespace travd::sim {

// Axis-aligned x-y rectangle, metres. The floor is sampled over it and every
// other surface is clipped to it.
struct SampleRegion {
  Eigen::Vector2d min_xy_m = Eigen::Vector2d::Zero();
  Eigen::Vector2d max_xy_m = Eigen::Vector2d::Zero();
};

struct SurfaceSamples {
  std::vector<Eigen::Vector3f> points_m;  // world (= map) frame
  std::vector<Eigen::Vector3f> normals;   // unit, outward
};

SurfaceSamples sample_scene_surfaces(const Scene& scene, const SampleRegion& region, double spacing_m);

struct GroundTruth {
  SparseGrid grid;
  FrameLabels labels;  // parallel to grid.columns()
  std::size_t surface_samples = 0;

  // The label of column (ix, iy), or nullptr when no surface fell in it.
  [[nodiscard]] const ColumnLabel* find(std::int32_t ix, std::int32_t iy) const;
};

struct GroundTruthConfig {
  double spacing_m = 0.01;
  GridConfig grid;
  LabelConfig label;
};

GroundTruth compute_ground_truth(const Scene& scene, const SampleRegion& region, const GroundTruthConfig& config);

// The region the ground truth must cover to label the observed columns
// exactly: their bounding box grown by margin_m (room for the step radius and
// the slope filter's neighbours). Empty coverage gives an empty region.
SampleRegion region_for_coverage(const CoverageMask& coverage, double margin_m);

// Raster of the covered bounding box: covered columns take their label
// (a covered column with no surface sample, or an inconclusive label, is not
// evaluated), others are not evaluated (kMapUnknown, state kUnobserved).
MapRaster ground_truth_raster(const GroundTruth& truth, const CoverageMask& coverage);

}  // namespace travd::sim
