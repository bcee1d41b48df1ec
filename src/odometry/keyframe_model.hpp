// The model each frame is registered against: a keyframe's camera-frame
// points and normals on a subsampled pixel grid, with projective lookup.
//
// Purpose: projective data association (no k-d tree): a point expressed in
// the keyframe's camera frame is projected with the pinhole intrinsics and
// paired with whatever the keyframe saw at that pixel. Rounding to the model's
// grid costs at most model_stride_px / 2 pixels of association error, which
// the point-to-plane residual tolerates (it slides along the plane).
//
// Contract: buffers are sized in the constructor for the intrinsics; assign()
// copies a NormalImage of exactly that resolution (else std::invalid_argument)
// and never allocates. A model pixel is usable when both its point and its
// normal are finite (NaN marks "none", as in NormalImage).
#pragma once

#include <cstddef>
#include <vector>

#include "core/types.hpp"
#include "odometry/local_normals.hpp"
#include "odometry/point_to_plane_kernel.hpp"

namespace travd {

class KeyframeModel {
 public:
  KeyframeModel(const Intrinsics& intrinsics, int model_stride_px);

  // Keeps every model_stride_px-th pixel of frame, in u and v; their normals
  // are normals.at() (prepared for frame) when normals.enabled(), else the frame's.
  void assign(const NormalImage& frame, const LocalNormals& normals);
  // Forgets the model (lookups fail until the next assign()).
  void clear() { valid_ = false; }
  [[nodiscard]] bool valid() const { return valid_; }

  // Index of the model pixel that point q (keyframe camera frame) projects
  // onto, or -1 when it falls behind the camera or outside the image.
  [[nodiscard]] int lookup(const Eigen::Vector3f& q) const {
    if (!(q.z() > 0.0f)) return -1;
    const float inv_z = 1.0f / q.z();
    const float u = fx_ * q.x() * inv_z + cx_ + 0.5f;  // + 0.5: round by truncation
    const float v = fy_ * q.y() * inv_z + cy_ + 0.5f;
    if (!(u >= 0.0f && v >= 0.0f && u < static_cast<float>(width_) && v < static_cast<float>(height_))) return -1;
    return static_cast<int>(v) * width_ + static_cast<int>(u);
  }
  [[nodiscard]] const Eigen::Vector3f& point(int index) const { return pixels_[static_cast<std::size_t>(index)].point; }
  [[nodiscard]] const Eigen::Vector3f& normal(int index) const { return pixels_[static_cast<std::size_t>(index)].normal; }
  // The model as the SIMD kernel reads it: one record per pixel (point, pad,
  // normal, pad: point_to_plane_kernel.hpp), row-major over width() x
  // height(), and the projection onto that grid (index = int(v) * width +
  // int(u) with u = fx x / z + cx + 0.5, ...).
  struct Projection {
    float fx, fy, cx, cy;
    int width, height;
  };
  [[nodiscard]] Projection projection() const { return {fx_, fy_, cx_, cy_, width_, height_}; }
  [[nodiscard]] const float* records() const { return pixels_.data()->point.data(); }
  [[nodiscard]] int width() const { return width_; }  // model grid
  [[nodiscard]] int image_width() const { return intrinsics_.width_px; }
  [[nodiscard]] int image_height() const { return intrinsics_.height_px; }
  [[nodiscard]] int height() const { return height_; }

 private:
  Intrinsics intrinsics_;
  int stride_;
  int width_, height_;  // model grid
  float fx_, fy_, cx_, cy_;  // intrinsics divided by the stride
  // Point and normal side by side: a lookup is a random access, and one
  // 32-byte aligned record costs one cache line where two arrays cost two
  // (and a 24-byte record sometimes two); the SIMD kernel loads it in two halves.
  struct alignas(odometry_detail::kRecordFloats * sizeof(float)) Pixel {
    Eigen::Vector3f point;
    float pad_after_point = 0.0f;
    Eigen::Vector3f normal;
    float pad_after_normal = 0.0f;
  };
  static_assert(sizeof(Pixel) == odometry_detail::kRecordFloats * sizeof(float) &&
                    offsetof(Pixel, normal) == odometry_detail::kRecordNormalOffset * sizeof(float),
                "records() must be laid out as point_to_plane_kernel.hpp says");
  std::vector<Pixel> pixels_;
  bool valid_ = false;
};

}  // namespace travd
