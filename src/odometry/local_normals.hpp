// The odometry's own small-support normals, from the points image the
// normals stage already provides, read only at the pixels the odometry uses
// (its samples and the keyframe model's pixels).
//
// Why: the normals stage's window (normals.window_m, 6 cm, the labelling's
// setting) blends the faces of small objects; the planes the point-to-plane
// residual is measured against are then tilted alike in the keyframe and the
// frame, and the estimate is biased (docs/odometry.md, "RPE on fr1_xyz").
//
// How: prepare() builds integral images (double) of x, y, z, 1, the six
// products and an edge count over the frame's even pixels (u, v both even:
// the keyframe model's grid at its default stride 2, and every sample pixel
// at the default strides), a quarter of the image; at() then costs O(1).
// Per pixel (u, v), read at the even pixel (u - u % 2, v - v % 2), point c:
//   half window r = int(clamp(0.5 * window_m * fx / z, 1, max_half_window_px) + 0.5)
//     (the normals stage's rule: r follows a metric window), taken on the even
//     grid: the even pixels within max(2, r - r % 2) pixels in u and v,
//     clipped to the image;
//   normal: the smallest eigenvector of their covariance (the adjugate's
//     largest column refined by two power steps: exact for a plane), unit,
//     n . c < 0; NaN when c has no depth, fewer than kMinValidFraction of the
//     window's grid points hold one, the window holds an edge point (one whose
//     depth jumps to a grid neighbour by more than jump_m_at_1m * z^2, z the
//     nearer: the normals stage's discontinuity rule on the grid), or the
//     points are nearly collinear.
//
// The per-pixel choice (keep_stage_within_deg > 0): the frame's own normal
// at (u, v) (the normals stage's, a wider window) is taken where the two
// agree within that angle: on a plane the wide window's is the less noisy.
// At 90 deg or more the stage's is taken wherever it has one, and the own
// normal fills only its gaps (the wide window spans a depth jump, the small
// one not); at() then returns the stage's without reading the integral
// images. (Summing each gap's window directly instead of building them was
// measured slower on fr1: 2.89 against 2.56 ms, docs/odometry.md.)
//
// Contract: pure; every buffer sized in the constructor, prepare() and at()
// never allocate. enabled() is false for window_m == 0 (the odometry then
// reads the normals stage's normals and prepare() does nothing). at() reads
// the frame last prepared.
#pragma once

#include <vector>

#include "core/types.hpp"

namespace travd {

class LocalNormals {
 public:
  static constexpr double kMinValidFraction = 0.6;

  // max_half_window_px in [1, 16].
  LocalNormals(const Intrinsics& intrinsics, double window_m, double jump_m_at_1m, int max_half_window_px = 16,
               double keep_stage_within_deg = 0.0);

  [[nodiscard]] bool enabled() const { return half_window_numerator_ > 0.0; }
  // r for a point at depth z (m); needs enabled().
  [[nodiscard]] int half_window_px(float z) const;
  // Builds the integral images of frame (of the intrinsics' size, else
  // std::invalid_argument); nothing when !enabled(). at() reads the frame's
  // normals (keep_stage_within_deg > 0): it must outlive the calls.
  void prepare(const NormalImage& frame);
  void prepare(const NormalImage&& frame) = delete;
  // The normal at pixel (u, v) of the prepared frame (inside the image), or NaN.
  [[nodiscard]] Eigen::Vector3f at(int u, int v) const;

 private:
  static constexpr int kChannels = 12;  // x y z n | xx xy xz yy | yz zz edges 0
  [[nodiscard]] std::size_t cell(int gu, int gv) const {
    return static_cast<std::size_t>(gv) * static_cast<std::size_t>(grid_w_) + static_cast<std::size_t>(gu);
  }
  [[nodiscard]] const double* entry(int gu, int gv) const {
    return integral_.data() + (static_cast<std::size_t>(gv) * static_cast<std::size_t>(grid_w_ + 1) +
                               static_cast<std::size_t>(gu)) * kChannels;
  }

  int width_, height_;    // image
  int grid_w_, grid_h_;   // even pixels
  double half_window_numerator_;  // 0.5 * window_m * fx
  double max_half_window_px_;
  float jump_per_m2_;
  float keep_stage_cos_;  // > 1: never the stage's
  bool gaps_only_;        // keep_stage_within_deg >= 90
  const NormalImage* frame_ = nullptr;
  std::vector<Eigen::Vector3f> grid_points_;  // the even pixels' points (NaN: none)
  std::vector<unsigned char> edge_;           // per grid point
  std::vector<double> integral_;              // (grid_h + 1) x (grid_w + 1) entries
};

}  // namespace travd
