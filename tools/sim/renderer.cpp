#include "sim/renderer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "core/angles.hpp"

namespace travd::sim {
namespace {
constexpr double kBeyondSurfaceM = 1e-4;
}  // namespace

CoverageMask::CoverageMask(double cell_m, std::int32_t min_ix, std::int32_t min_iy, std::int32_t width,
                           std::int32_t height)
    : cell_m_(cell_m),
      min_ix_(min_ix),
      min_iy_(min_iy),
      width_(std::max(width, 0)),
      height_(std::max(height, 0)),
      bits_(static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_), 0),
      seen_min_ix_(std::numeric_limits<std::int32_t>::max()),
      seen_min_iy_(std::numeric_limits<std::int32_t>::max()),
      seen_max_ix_(std::numeric_limits<std::int32_t>::min()),
      seen_max_iy_(std::numeric_limits<std::int32_t>::min()) {}

void CoverageMask::mark(const Eigen::Vector3d& point_m) {
  const double fx = std::floor(point_m.x() / cell_m_) - static_cast<double>(min_ix_);
  const double fy = std::floor(point_m.y() / cell_m_) - static_cast<double>(min_iy_);
  if (!(fx >= 0.0 && fy >= 0.0 && fx < static_cast<double>(width_) && fy < static_cast<double>(height_))) return;
  const auto x = static_cast<std::int32_t>(fx);
  const auto y = static_cast<std::int32_t>(fy);
  std::uint8_t& bit = bits_[static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) +
                            static_cast<std::size_t>(x)];
  if (bit) return;
  bit = 1;
  ++covered_count_;
  seen_min_ix_ = std::min(seen_min_ix_, x + min_ix_);
  seen_min_iy_ = std::min(seen_min_iy_, y + min_iy_);
  seen_max_ix_ = std::max(seen_max_ix_, x + min_ix_);
  seen_max_iy_ = std::max(seen_max_iy_, y + min_iy_);
}

bool CoverageMask::covered(std::int32_t ix, std::int32_t iy) const {
  const std::int64_t x = std::int64_t{ix} - min_ix_;
  const std::int64_t y = std::int64_t{iy} - min_iy_;
  if (x < 0 || y < 0 || x >= width_ || y >= height_) return false;
  return bits_[static_cast<std::size_t>(y * width_ + x)] != 0;
}

void CoverageMask::covered_bounds(std::int32_t& min_ix, std::int32_t& min_iy, std::int32_t& max_ix,
                                  std::int32_t& max_iy) const {
  if (covered_count_ == 0) {
    min_ix = min_iy = 0;
    max_ix = max_iy = -1;
    return;
  }
  min_ix = seen_min_ix_;
  min_iy = seen_min_iy_;
  max_ix = seen_max_ix_;
  max_iy = seen_max_iy_;
}

DepthRenderer::DepthRenderer(const Scene& scene, const Intrinsics& intrinsics, const KinectConfig& kinect)
    : raycaster_(scene), intrinsics_(intrinsics), kinect_(kinect) {
  ray_cam_.resize(static_cast<std::size_t>(intrinsics.width_px) * static_cast<std::size_t>(intrinsics.height_px));
  double min_axis_cos = 1.0;
  for (int v = 0; v < intrinsics.height_px; ++v) {
    for (int u = 0; u < intrinsics.width_px; ++u) {
      const Eigen::Vector3d d((static_cast<double>(u) - intrinsics.cx_px) / intrinsics.fx_px,
                              (static_cast<double>(v) - intrinsics.cy_px) / intrinsics.fy_px, 1.0);
      const Eigen::Vector3d unit = d.normalized();
      ray_cam_[static_cast<std::size_t>(v) * static_cast<std::size_t>(intrinsics.width_px) +
               static_cast<std::size_t>(u)] = unit;
      min_axis_cos = std::min(min_axis_cos, unit.z());
    }
  }
  // A surface slightly beyond max range can still be measured inside it after
  // noise; four sigma of slack keeps those pixels.
  const double far_m = kinect.max_range_m + 4.0 * kinect_.depth_sigma_m(kinect.max_range_m);
  max_ray_m_ = far_m / min_axis_cos;
}

void DepthRenderer::render(const CameraToMap& camera_to_world, SimRandom& rng, DepthImage& out,
                           CoverageMask* coverage) {
  if (out.width_px != intrinsics_.width_px || out.height_px != intrinsics_.height_px) {
    out.resize(intrinsics_.width_px, intrinsics_.height_px);
  }
  const Eigen::Matrix3d rotation = camera_to_world.linear();
  const Eigen::Vector3d origin = camera_to_world.translation();
  raycaster_.prepare_view(origin, rotation.col(2), max_ray_m_);
  const KinectConfig& cfg = kinect_.config();
  const double far_m = cfg.max_range_m + 4.0 * kinect_.depth_sigma_m(cfg.max_range_m);
  const double cos_dropout_start = std::cos(travd::radians_from_degrees(cfg.dropout_start_deg));

  Ray ray;
  ray.origin_m = origin;
  for (std::size_t i = 0; i < ray_cam_.size(); ++i) {
    const Eigen::Vector3d& d_cam = ray_cam_[i];
    ray.direction = rotation * d_cam;
    const RayHit hit = raycaster_.nearest(ray, far_m / d_cam.z());
    if (!hit.hit()) {
      out.depth_m[i] = 0.0f;
      continue;
    }
    const double true_depth_m = hit.distance_m * d_cam.z();
    if (coverage && true_depth_m >= cfg.min_range_m && true_depth_m <= cfg.max_range_m) {
      // A hair past the surface, so a face lying on a cell boundary counts
      // for the solid's column, as in the ground truth's sampling.
      coverage->mark(origin + (hit.distance_m + kBeyondSurfaceM) * ray.direction);
    }
    const double cos_incidence = std::min(1.0, std::abs(hit.normal.dot(ray.direction)));
    // Below the dropout onset the exact angle does not matter (and acos is costly).
    const double incidence_deg =
        cos_incidence > cos_dropout_start ? 0.0 : travd::degrees_from_radians(std::acos(cos_incidence));
    out.depth_m[i] = static_cast<float>(kinect_.measure_m(true_depth_m, incidence_deg, rng));
  }
}

}  // namespace travd::sim
