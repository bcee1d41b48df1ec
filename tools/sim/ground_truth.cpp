#include "sim/ground_truth.hpp"

#include <algorithm>
#include <cmath>
#include <functional>

namespace travd::sim {
namespace {

// How far in front of a face the inside test looks, and how far into its solid
// a face sample is moved; both far below the sampling and cell sizes.
constexpr double kVisibilityProbeM = 1e-3;
constexpr double kInwardShiftM = 1e-4;

class Sampler {
 public:
  Sampler(const std::vector<ConvexSolid>& solids, const SampleRegion& region, double spacing_m, SurfaceSamples& out)
      : solids_(solids), region_(region), spacing_m_(spacing_m), out_(out) {}

  bool in_region(const Eigen::Vector3d& p) const {
    return p.x() >= region_.min_xy_m.x() && p.x() < region_.max_xy_m.x() && p.y() >= region_.min_xy_m.y() &&
           p.y() < region_.max_xy_m.y();
  }

  // The parallelogram corner + [0,1] edge_a + [0,1] edge_b, keeping points for
  // which keep(p) holds.
  void face(const Eigen::Vector3d& corner, const Eigen::Vector3d& edge_a, const Eigen::Vector3d& edge_b,
            const Eigen::Vector3d& outward, const std::function<bool(const Eigen::Vector3d&)>& keep = {}) {
    const int na = std::max(1, static_cast<int>(std::ceil(edge_a.norm() / spacing_m_ - 1e-9)));
    const int nb = std::max(1, static_cast<int>(std::ceil(edge_b.norm() / spacing_m_ - 1e-9)));
    const Eigen::Vector3d n = outward.normalized();
    for (int i = 0; i < na; ++i) {
      for (int j = 0; j < nb; ++j) {
        const Eigen::Vector3d p = corner + (i + 0.5) / na * edge_a + (j + 0.5) / nb * edge_b;
        if (keep && !keep(p)) continue;
        add(p - kInwardShiftM * n, p, n);
      }
    }
  }

  void floor() {
    const double s = spacing_m_;
    const auto i0 = static_cast<long>(std::floor(region_.min_xy_m.x() / s));
    const auto i1 = static_cast<long>(std::ceil(region_.max_xy_m.x() / s));
    const auto j0 = static_cast<long>(std::floor(region_.min_xy_m.y() / s));
    const auto j1 = static_cast<long>(std::ceil(region_.max_xy_m.y() / s));
    for (long i = i0; i < i1; ++i) {
      for (long j = j0; j < j1; ++j) {
        const Eigen::Vector3d p((static_cast<double>(i) + 0.5) * s, (static_cast<double>(j) + 0.5) * s, 0.0);
        add(p, p, Eigen::Vector3d::UnitZ());
      }
    }
  }

 private:
  void add(const Eigen::Vector3d& stored, const Eigen::Vector3d& on_surface, const Eigen::Vector3d& n) {
    if (!in_region(stored)) return;
    if (scene_contains(solids_, on_surface + kVisibilityProbeM * n)) return;
    out_.points_m.push_back(stored.cast<float>());
    out_.normals.push_back(n.cast<float>());
  }

  const std::vector<ConvexSolid>& solids_;
  SampleRegion region_;
  double spacing_m_;
  SurfaceSamples& out_;
};

void sample_box(Sampler& sampler, const Box& box) {
  const Eigen::Vector3d size = box.max_m - box.min_m;
  for (int axis = 0; axis < 3; ++axis) {
    const int a = (axis + 1) % 3;
    const int b = (axis + 2) % 3;
    const Eigen::Vector3d edge_a = size[a] * Eigen::Vector3d::Unit(a);
    const Eigen::Vector3d edge_b = size[b] * Eigen::Vector3d::Unit(b);
    const Eigen::Vector3d e = Eigen::Vector3d::Unit(axis);
    sampler.face(box.min_m, edge_a, edge_b, -e);
    sampler.face(box.min_m + size[axis] * e, edge_a, edge_b, e);
  }
}

void sample_ramp(Sampler& sampler, const Ramp& ramp) {
  const int a = ramp.axis == RampAxis::kX ? 0 : 1;  // rising axis
  const int b = 1 - a;
  const Eigen::Vector3d ua = Eigen::Vector3d::Unit(a);
  const Eigen::Vector3d ub = Eigen::Vector3d::Unit(b);
  const Eigen::Vector3d uz = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d lo(ramp.min_xy_m.x(), ramp.min_xy_m.y(), 0.0);
  const double length = ramp.max_xy_m[a] - ramp.min_xy_m[a];
  const double width = ramp.max_xy_m[b] - ramp.min_xy_m[b];
  const double h0 = ramp.start_height_m;
  const double h1 = ramp.end_height_m;

  // Top: from the start edge at h0 to the end edge at h1.
  Eigen::Vector3d top_normal = uz;
  top_normal[a] = -(h1 - h0) / length;
  sampler.face(lo + h0 * uz, length * ua + (h1 - h0) * uz, width * ub, top_normal);
  // Ends (vertical rectangles of height h0 and h1; a zero-height end is no face).
  if (h0 > 0.0) sampler.face(lo, width * ub, h0 * uz, -ua);
  if (h1 > 0.0) sampler.face(lo + length * ua, width * ub, h1 * uz, ua);
  // Sides: trapezoids under the top, sampled as their bounding rectangles.
  const double h_max = std::max(h0, h1);
  const auto under_top = [&ramp](const Eigen::Vector3d& p) {
    return p.z() <= ramp_height_at(ramp, Eigen::Vector2d(p.x(), p.y()));
  };
  sampler.face(lo, length * ua, h_max * uz, -ub, under_top);
  sampler.face(lo + width * ub, length * ua, h_max * uz, ub, under_top);
  // The bottom rests on the floor and is never visible.
}

}  // namespace

SurfaceSamples sample_scene_surfaces(const Scene& scene, const SampleRegion& region, double spacing_m) {
  const std::vector<ConvexSolid> solids = scene_solids(scene);
  SurfaceSamples samples;
  const Eigen::Vector2d extent = (region.max_xy_m - region.min_xy_m).cwiseMax(0.0);
  samples.points_m.reserve(static_cast<std::size_t>(extent.prod() / (spacing_m * spacing_m) * 1.5) + 1024);
  samples.normals.reserve(samples.points_m.capacity());
  Sampler sampler(solids, region, spacing_m, samples);
  sampler.floor();
  for (const Box& box : scene.boxes) sample_box(sampler, box);
  for (const Box& box : scene.overhangs) sample_box(sampler, box);
  for (const Ramp& ramp : scene.ramps) sample_ramp(sampler, ramp);
  return samples;
}

const ColumnLabel* GroundTruth::find(std::int32_t ix, std::int32_t iy) const {
  const std::int64_t i = grid.find_column(ix, iy);
  if (i < 0 || static_cast<std::size_t>(i) >= labels.columns.size()) return nullptr;
  return &labels.columns[static_cast<std::size_t>(i)];
}

GroundTruth compute_ground_truth(const Scene& scene, const SampleRegion& region, const GroundTruthConfig& config) {
  const SurfaceSamples samples = sample_scene_surfaces(scene, region, config.spacing_m);
  GroundTruth truth{SparseGrid(config.grid), {}, samples.points_m.size()};
  const double cell_m = config.grid.cell_m;
  const Eigen::Vector2d extent = (region.max_xy_m - region.min_xy_m).cwiseMax(0.0);
  const auto max_columns = static_cast<std::size_t>((std::ceil(extent.x() / cell_m) + 2.0) *
                                                    (std::ceil(extent.y() / cell_m) + 2.0));
  truth.grid.reserve(samples.points_m.size(), max_columns);
  truth.grid.build_map_frame(samples.points_m, samples.normals);
  Labeller labeller(config.label, cell_m);
  labeller.reserve(truth.grid.columns().size());
  truth.labels.reserve(truth.grid.columns().size());
  labeller.label(truth.grid, Eigen::Vector3d::Zero(), truth.labels);
  return truth;
}

SampleRegion region_for_coverage(const CoverageMask& coverage, double margin_m) {
  std::int32_t min_ix = 0, min_iy = 0, max_ix = -1, max_iy = -1;
  coverage.covered_bounds(min_ix, min_iy, max_ix, max_iy);
  SampleRegion region;
  if (max_ix < min_ix) return region;
  const double c = coverage.cell_m();
  region.min_xy_m = Eigen::Vector2d(min_ix * c - margin_m, min_iy * c - margin_m);
  region.max_xy_m = Eigen::Vector2d((max_ix + 1) * c + margin_m, (max_iy + 1) * c + margin_m);
  return region;
}

MapRaster ground_truth_raster(const GroundTruth& truth, const CoverageMask& coverage) {
  std::int32_t min_ix = 0, min_iy = 0, max_ix = -1, max_iy = -1;
  coverage.covered_bounds(min_ix, min_iy, max_ix, max_iy);
  MapRaster raster;
  raster.resolution_m = coverage.cell_m();
  if (max_ix < min_ix) {  // nothing seen: a single unevaluated cell
    min_ix = max_ix = min_iy = max_iy = 0;
  }
  raster.width_px = max_ix - min_ix + 1;
  raster.height_px = max_iy - min_iy + 1;
  raster.origin_x_m = min_ix * raster.resolution_m;
  raster.origin_y_m = min_iy * raster.resolution_m;
  const std::size_t n = static_cast<std::size_t>(raster.width_px) * static_cast<std::size_t>(raster.height_px);
  raster.cells.assign(n, kMapUnknown);
  raster.state.assign(n, static_cast<std::uint8_t>(CellState::kUnobserved));
  for (int row = 0; row < raster.height_px; ++row) {
    const std::int32_t iy = max_iy - row;
    for (int column = 0; column < raster.width_px; ++column) {
      const std::int32_t ix = min_ix + column;
      if (!coverage.covered(ix, iy)) continue;
      const ColumnLabel* label = truth.find(ix, iy);
      // Inconclusive only happens at the border of the sampled region, which
      // region_for_coverage() keeps away from covered columns.
      if (!label || !label->conclusive) continue;
      const bool traversable = label->label == Traversability::kTraversable;
      const std::size_t i = raster.index(column, row);
      raster.cells[i] = traversable ? kMapTraversable : kMapNonTraversable;
      raster.state[i] =
          static_cast<std::uint8_t>(traversable ? CellState::kTraversable : CellState::kNonTraversable);
    }
  }
  return raster;
}

}  // namespace travd::sim
