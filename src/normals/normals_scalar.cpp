// The scalar reference kernel of the integral-image normals: the steps of
// normals_kernel.hpp written out one pixel at a time, in double, with Eigen's
// direct 3x3 eigen solver. It runs on any x86-64 and defines what the AVX2
// kernel (normals_avx2.cpp) must reproduce: the validity masks and points bit
// for bit, the normals within a small angle (tests/normals/test_normals.cpp).

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

#include "normals/normals.hpp"
#include "normals/normals_kernel.hpp"

namespace travd::normals_detail {
namespace {

namespace nd = normals_detail;

constexpr double kInvQuantum = 1.0 / kPointQuantumM;

// Round half to even (normals_kernel.hpp, kRoundingShift); the AVX2 kernel's
// quantised() forms the same integers.
double round_half_even(double v) { return (v + kRoundingShift) - kRoundingShift; }

class ScalarKernel {
 public:
  ScalarKernel(const nd::KernelView& view, const nd::KernelFrame& frame) : k_(view), f_(frame) {}

  void run() {
    std::fill_n(slot(0), k_.ring_row_entries * nd::kEntryDoubles, 0.0);
    int built = 0;  // integral rows 0..built are in the ring
    for (int v = 0; v < k_.height_px; ++v) {
      const int needed = std::min(v + k_.max_half_window_px + 1, k_.height_px);
      while (built < needed) build_integral_row(built++);
      output_row(v);
    }
  }

 private:
  [[nodiscard]] bool has_depth(float z) const { return z >= k_.min_depth_f && z <= k_.max_depth_f; }
  [[nodiscard]] float depth(int u, int v) const { return f_.depth_m[static_cast<std::ptrdiff_t>(v) * k_.width_px + u]; }
  [[nodiscard]] bool jumps(float a, float b) const {
    if (!has_depth(a) || !has_depth(b)) return false;
    const float m = a < b ? a : b;
    return std::fabs(a - b) > k_.jump_per_m2 * (m * m);
  }
  [[nodiscard]] bool is_edge(int u, int v) const {
    const float z = depth(u, v);
    return (u + 1 < k_.width_px && jumps(z, depth(u + 1, v))) || (u > 0 && jumps(depth(u - 1, v), z)) ||
           (v > 0 && jumps(depth(u, v - 1), z)) || (v + 1 < k_.height_px && jumps(z, depth(u, v + 1)));
  }
  double* slot(int integral_row) {
    return k_.ring + static_cast<std::ptrdiff_t>(integral_row % k_.ring_rows) * k_.ring_row_entries * nd::kEntryDoubles;
  }

  // Image row r -> integral row r + 1.
  void build_integral_row(int r) {
    const double* prev = slot(r);
    double* out = slot(r + 1);
    double acc[nd::kEntryDoubles] = {};
    for (int u = 0; u < k_.width_px; ++u) {
      const float z = depth(u, r);
      double e[nd::kEntryDoubles] = {};
      if (has_depth(z)) {
        const double zd = z;
        const double x = round_half_even(k_.col_xq[u] * zd);
        const double y = round_half_even(k_.row_yq[r] * zd);
        const double zq = round_half_even(zd * kInvQuantum);
        const double entry[nd::kEntryDoubles] = {
            x, y, zq, 1.0, x * x, x * y, x * zq, y * y, y * zq, zq * zq, is_edge(u, r) ? 1.0 : 0.0, 0.0};
        std::copy_n(entry, nd::kEntryDoubles, e);
      }
      const std::ptrdiff_t at = static_cast<std::ptrdiff_t>(u + 1) * nd::kEntryDoubles;
      for (int i = 0; i < nd::kEntryDoubles; ++i) {
        acc[i] += e[i];
        out[at + i] = prev[at + i] + acc[i];
      }
    }
  }

  // A pixel whose window is not evaluated (KernelView::evaluate_every_nth_row
  // and _column): the valid normal of its neighbour (above, or left), turned
  // towards the camera as seen from this pixel's point p, else NaN (normal is
  // NaN on entry).
  static void copy_neighbour_normal(const float* above, const Eigen::Vector3d& p, float* normal) {
    if (std::isnan(above[0])) return;
    const double dot = static_cast<double>(above[0]) * p.x() + static_cast<double>(above[1]) * p.y() +
                       static_cast<double>(above[2]) * p.z();
    const float sign = dot > 0.0 ? -1.0f : 1.0f;
    for (int i = 0; i < 3; ++i) normal[i] = sign * above[i];
  }

  void output_row(int v) {
    constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
    const int w = k_.width_px;
    const int h = k_.height_px;
    const bool copied_row = v % k_.evaluate_every_nth_row != 0;
    const int column_step = copied_row ? 1 : k_.evaluate_every_nth_column;
    for (int u = 0; u < w; ++u) {
      const std::ptrdiff_t px = static_cast<std::ptrdiff_t>(v) * w + u;
      float* point = f_.points_m + 3 * px;
      float* normal = f_.normals + 3 * px;
      normal[0] = normal[1] = normal[2] = kNaN;
      const float z = depth(u, v);
      if (!has_depth(z)) {
        point[0] = point[1] = point[2] = kNaN;
        continue;
      }
      const double zd = z;
      const Eigen::Vector3d p(k_.col_x[u] * zd, k_.row_y[v] * zd, zd);
      point[0] = static_cast<float>(p.x());
      point[1] = static_cast<float>(p.y());
      point[2] = z;
      if (copied_row || u % column_step != 0) {
        copy_neighbour_normal(copied_row ? normal - static_cast<std::ptrdiff_t>(3) * w : normal - 3, p, normal);
        continue;
      }

      double q = k_.half_window_numerator / zd;
      if (q < k_.min_half_window_px) q = k_.min_half_window_px;
      if (q > k_.max_half_window_px) q = k_.max_half_window_px;
      const int half = static_cast<int>(q + 0.5);
      const int c0 = std::max(u - half, 0);
      const int c1 = std::min(u + half + 1, w);
      const int r0 = std::max(v - half, 0);
      const int r1 = std::min(v + half + 1, h);
      const double* top = slot(r0);
      const double* bottom = slot(r1);
      const std::ptrdiff_t a0 = static_cast<std::ptrdiff_t>(c0) * nd::kEntryDoubles;
      const std::ptrdiff_t a1 = static_cast<std::ptrdiff_t>(c1) * nd::kEntryDoubles;
      double s[nd::kEntryDoubles];
      for (int i = 0; i < nd::kEntryDoubles; ++i) {
        s[i] = (bottom[a1 + i] - bottom[a0 + i]) - (top[a1 + i] - top[a0 + i]);
      }
      const double n = s[nd::kCountLane];
      const double area = static_cast<double>((c1 - c0) * (r1 - r0));
      if (!(n >= k_.min_valid_fraction * area) || s[nd::kEdgeLane] != 0.0) continue;

      // Exact: every product is an integer below 2^53 (see check_config).
      const double cxx = n * s[4] - s[0] * s[0];
      const double cxy = n * s[5] - s[0] * s[1];
      const double cxz = n * s[6] - s[0] * s[2];
      const double cyy = n * s[7] - s[1] * s[1];
      const double cyz = n * s[8] - s[1] * s[2];
      const double czz = n * s[9] - s[2] * s[2];
      const double tr = (cxx + cyy) + czz;
      const double m2 = ((cxx * cyy - cxy * cxy) + (cxx * czz - cxz * cxz)) + (cyy * czz - cyz * cyz);
      if (!(tr > 0.0 && m2 >= nd::kMinSpreadRatio * (tr * tr))) continue;

      Eigen::Matrix3d cov;
      cov << cxx, cxy, cxz, cxy, cyy, cyz, cxz, cyz, czz;
      cov /= tr;
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver;
      solver.computeDirect(cov, Eigen::ComputeEigenvectors);
      Eigen::Vector3d nrm = solver.eigenvectors().col(0).normalized();
      if (nrm.dot(p) > 0.0) nrm = -nrm;
      normal[0] = static_cast<float>(nrm.x());
      normal[1] = static_cast<float>(nrm.y());
      normal[2] = static_cast<float>(nrm.z());
    }
  }

  nd::KernelView k_;
  nd::KernelFrame f_;
};

}  // namespace

void compute_normals_scalar(const KernelView& view, const KernelFrame& frame) { ScalarKernel(view, frame).run(); }

}  // namespace travd::normals_detail
