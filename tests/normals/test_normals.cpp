// NormalEstimator: analytic planes (near, far, far sideways), validity rules,
// orientation, and agreement of the AVX2 path with the scalar reference.

#include <Eigen/Eigenvalues>
#include <catch2/catch.hpp>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "normals/depth_scenes.hpp"
#include "normals/normals.hpp"
#include "core/angles.hpp"

namespace travd {
namespace {

// These tests define the window evaluation itself, so every pixel's window is
// evaluated; the default 2x2 lattice and its copy rule are checked against
// this in test_normals_rows.cpp.
NormalsConfig every_window() {
  NormalsConfig c;
  c.evaluate_every_nth_row = 1;
  c.evaluate_every_nth_column = 1;
  return c;
}

using test::angle_deg;
using test::Plane;
using test::plane_through;
using test::towards_camera;

constexpr NormalsPath kBothPaths[] = {NormalsPath::kScalar, NormalsPath::kSimd};

const char* path_name(NormalsPath p) { return p == NormalsPath::kScalar ? "scalar" : "simd"; }

bool finite(const Eigen::Vector3f& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }
bool all_nan(const Eigen::Vector3f& v) { return std::isnan(v.x()) && std::isnan(v.y()) && std::isnan(v.z()); }

std::size_t index(const Intrinsics& k, int u, int v) { return static_cast<std::size_t>(v * k.width_px + u); }

NormalImage estimate(const NormalsConfig& config, const Intrinsics& k, NormalsPath path, const DepthImage& depth) {
  NormalEstimator estimator(config, k, path);
  NormalImage out;
  estimator.compute(depth, out);
  return out;
}

bool has_depth(const NormalsConfig& c, float z) {
  return static_cast<double>(z) >= c.min_depth_m && static_cast<double>(z) <= c.max_depth_m;
}

struct PlaneCheck {
  std::size_t with_depth = 0;
  std::size_t with_normal = 0;
  double max_angle_deg = 0.0;
  double max_length_error = 0.0;
  double max_point_error_m = 0.0;
  std::size_t away_from_camera = 0;
  std::size_t bad_invalid_pixels = 0;  // no depth but a finite point or normal
};

// Compares every pixel with the analytic plane: points, normals, orientation.
PlaneCheck check_plane(const Plane& plane, const Intrinsics& k, const NormalsConfig& c, const DepthImage& depth,
                       const NormalImage& out) {
  PlaneCheck r;
  for (int v = 0; v < k.height_px; ++v) {
    for (int u = 0; u < k.width_px; ++u) {
      const std::size_t i = index(k, u, v);
      const float z = depth.depth_m[i];
      if (!has_depth(c, z)) {
        if (!all_nan(out.points_m[i]) || !all_nan(out.normals[i])) ++r.bad_invalid_pixels;
        continue;
      }
      ++r.with_depth;
      const Eigen::Vector3d p = test::pixel_ray(k, u, v) * static_cast<double>(z);
      r.max_point_error_m = std::max(r.max_point_error_m, (out.points_m[i].cast<double>() - p).norm());
      if (!finite(out.normals[i])) continue;
      ++r.with_normal;
      const Eigen::Vector3d n = out.normals[i].cast<double>();
      r.max_angle_deg = std::max(r.max_angle_deg, angle_deg(n, towards_camera(plane.normal, p)));
      r.max_length_error = std::max(r.max_length_error, std::fabs(n.norm() - 1.0));
      if (!(n.dot(p) < 0.0)) ++r.away_from_camera;
    }
  }
  return r;
}

Eigen::Vector3d rotated_facing(const Eigen::Vector3d& axis, double deg) {
  return Eigen::AngleAxisd(travd::radians_from_degrees(deg), axis.normalized()) * Eigen::Vector3d(0, 0, -1);
}

}  // namespace

TEST_CASE("normals: planes at several orientations and depths give their exact normal", "[normals]") {
  const NormalsConfig config = every_window();
  const std::vector<Eigen::Vector3d> normals = {Eigen::Vector3d(0, 0, -1), rotated_facing({1, 0, 0}, 35.0),
                                                rotated_facing({0, 1, 0}, -50.0), rotated_facing({1, 1, 0}, 60.0),
                                                rotated_facing({1, 0, 0}, -75.0)};
  for (const Intrinsics& k : {Intrinsics::kinect_default(640, 480), Intrinsics::kinect_default(320, 240)}) {
    for (const NormalsPath path : kBothPaths) {
      NormalEstimator estimator(config, k, path);
      NormalImage out;
      for (const Eigen::Vector3d& n : normals) {
        for (const double centre_depth_m : {1.0, 2.5, 4.0}) {
          const Plane plane = plane_through(n, {0.0, 0.0, centre_depth_m});
          const DepthImage depth = test::render_plane(plane, k);
          estimator.compute(depth, out);
          const PlaneCheck r = check_plane(plane, k, config, depth, out);
          INFO(path_name(path) << " " << k.width_px << "x" << k.height_px << " normal " << n.transpose() << " at "
                               << centre_depth_m << " m");
          REQUIRE(r.with_depth > 0);
          CHECK(r.bad_invalid_pixels == 0);
          CHECK(r.max_point_error_m < 1e-5);
          CHECK(static_cast<double>(r.with_normal) >= 0.95 * static_cast<double>(r.with_depth));
          CHECK(r.max_angle_deg <= 1.0);
          CHECK(r.max_length_error < 1e-5);
          CHECK(r.away_from_camera == 0);
        }
      }
    }
  }
}

TEST_CASE("normals: planes 8-9 m away and far to the side keep exact normals", "[normals]") {
  // Float integral images of E[xx] - E[x]^2 lose all precision here (z^2 = 72
  // m^2 against a patch variance of ~1e-4 m^2); the exact fixed point does not.
  NormalsConfig config = every_window();
  config.max_depth_m = kMaxSupportedDepthM;
  const Intrinsics k = Intrinsics::kinect_default(640, 480);
  struct Case {
    const char* name;
    Plane plane;
    double min_depth_m;
  };
  const Case cases[] = {
      // Tilted so depth runs from 8 m to 9 m across the image.
      {"8-9 m", plane_through(rotated_facing({0, 1, 0}, 5.5), {0.0, 0.0, 8.5}), 7.9},
      // A wall 4.5 m to the left, seen at 7.4-10 m: |x| up to 4.5 m.
      {"wall x=-4.5 m", plane_through({1, 0, 0}, {-4.5, 0.0, 0.0}), 7.0},
      // A ceiling 3.5 m up, tilted, seen at the top edge of the image.
      {"ceiling y=-3.5 m", plane_through(Eigen::Vector3d(0.1, 1.0, 0.05), {0.0, -3.5, 0.0}), 6.0},
  };
  // At the hard limits (10 m, 33 x 33 windows) the sums are largest.
  NormalsConfig widest = config;
  widest.min_half_window_px = kMaxSupportedHalfWindowPx;
  widest.max_half_window_px = kMaxSupportedHalfWindowPx;
  for (const Case& c : cases) {
    const DepthImage depth = test::render_plane(c.plane, k);
    // Coverage: the ceiling is a strip ~30 rows tall, so 33x33 windows near
    // its lower edge (where depth passes 10 m) lack valid points.
    struct Variant {
      NormalsConfig cfg;
      const char* name;
      double min_coverage;
    };
    for (const auto& [cfg, cfg_name, min_coverage] :
         {Variant{config, "default windows", 0.9}, Variant{widest, "33x33 windows", 0.8}}) {
      for (const NormalsPath path : kBothPaths) {
        const NormalImage out = estimate(cfg, k, path, depth);
        const PlaneCheck r = check_plane(c.plane, k, cfg, depth, out);
        INFO(c.name << " " << cfg_name << " " << path_name(path));
        REQUIRE(r.with_depth > 5000);
        // Really far: every valid pixel is beyond min_depth_m.
        std::size_t nearer = 0;
        for (const float z : depth.depth_m) nearer += has_depth(config, z) && z < c.min_depth_m ? 1 : 0;
        REQUIRE(nearer == 0);
        CHECK(static_cast<double>(r.with_normal) >= min_coverage * static_cast<double>(r.with_depth));
        CHECK(r.max_angle_deg <= 1.0);
        CHECK(r.away_from_camera == 0);
      }
    }
  }
}

TEST_CASE("normals: pixels without usable depth get a NaN point and normal", "[normals]") {
  const NormalsConfig config = every_window();  // depth range [0.4, 5.0] m
  const Intrinsics k = Intrinsics::kinect_default(320, 240);
  DepthImage depth;
  depth.resize(k.width_px, k.height_px);
  std::fill(depth.depth_m.begin(), depth.depth_m.end(), 2.0f);
  struct Probe {
    int u, v;
    float z;
    bool valid;
  };
  const Probe probes[] = {
      {40, 40, 0.0f, false},
      {80, 40, std::numeric_limits<float>::quiet_NaN(), false},
      {120, 40, std::numeric_limits<float>::infinity(), false},
      {160, 40, -1.0f, false},
      {200, 40, std::nextafter(0.4f, 0.0f), false},  // just below min_depth_m
      {240, 40, 5.0001f, false},
      {40, 120, 0.4f, true},  // min_depth_m itself is inside the range
      {80, 120, 5.0f, true},
  };
  for (const Probe& p : probes) depth.depth_m[index(k, p.u, p.v)] = p.z;
  for (const NormalsPath path : kBothPaths) {
    const NormalImage out = estimate(config, k, path, depth);
    for (const Probe& p : probes) {
      INFO(path_name(path) << " z = " << p.z);
      const std::size_t i = index(k, p.u, p.v);
      if (p.valid) {
        CHECK(out.points_m[i].z() == p.z);
      } else {
        CHECK(all_nan(out.points_m[i]));
        CHECK(all_nan(out.normals[i]));
        // The neighbour still has a point and (one hole in the window) a normal.
        CHECK(finite(out.points_m[i + 1]));
        CHECK(finite(out.normals[i + 1]));
      }
    }
  }
}

TEST_CASE("normals: a window with too few valid points gives no normal", "[normals]") {
  // A wall at 1.5 m with every odd column missing and an 11 x 11 window: a
  // window centred on a valid (even) column holds 5 of its 11 columns, 45.5 %
  // of its pixels; where the image border clips it, at most 50 %.
  const Intrinsics k = Intrinsics::kinect_default(320, 240);
  DepthImage depth;
  depth.resize(k.width_px, k.height_px);
  for (int v = 0; v < k.height_px; ++v) {
    for (int u = 0; u < k.width_px; u += 2) depth.depth_m[index(k, u, v)] = 1.5f;
  }
  NormalsConfig config = every_window();
  config.min_half_window_px = 5;
  config.max_half_window_px = 5;
  // Interior pixels whose window is not clipped by the left or right border.
  const auto interior_with_normal = [&](const NormalImage& out) {
    std::size_t good = 0;
    for (int v = 0; v < k.height_px; ++v) {
      for (int u = 6; u < k.width_px - 6; u += 2) {
        const Eigen::Vector3f& n = out.normals[index(k, u, v)];
        if (finite(n) && angle_deg(n.cast<double>(), {0, 0, -1}) < 0.1) ++good;
      }
    }
    return good;
  };
  const std::size_t interior = static_cast<std::size_t>(k.height_px * (k.width_px - 12) / 2);
  for (const NormalsPath path : kBothPaths) {
    INFO(path_name(path));
    config.min_valid_fraction = 0.6;
    NormalImage out = estimate(config, k, path, depth);
    std::size_t with_normal = 0;
    for (const auto& n : out.normals) with_normal += finite(n) ? 1 : 0;
    CHECK(with_normal == 0);

    config.min_valid_fraction = 0.46;  // just above 5/11
    out = estimate(config, k, path, depth);
    CHECK(interior_with_normal(out) == 0);

    config.min_valid_fraction = 0.45;  // just below 5/11
    out = estimate(config, k, path, depth);
    CHECK(interior_with_normal(out) == interior);
  }
}

TEST_CASE("normals: a window across a depth discontinuity gives no normal", "[normals]") {
  // Walls at 1.0 m and 1.5 m meeting at column 160 (or row 120): the jump of
  // 0.5 m exceeds 0.03 m * 1^2, so columns 159 and 160 are edge pixels and,
  // with half window 4, pixels whose window reaches them (columns 155..164,
  // or rows 115..124) get no normal; every other pixel does.
  const Intrinsics k = Intrinsics::kinect_default(320, 240);
  NormalsConfig config = every_window();
  config.min_half_window_px = 4;
  config.max_half_window_px = 4;
  for (const bool vertical_edge : {true, false}) {
    DepthImage depth;
    depth.resize(k.width_px, k.height_px);
    for (int v = 0; v < k.height_px; ++v) {
      for (int u = 0; u < k.width_px; ++u) {
        const bool near = vertical_edge ? u < 160 : v < 120;
        depth.depth_m[index(k, u, v)] = near ? 1.0f : 1.5f;
      }
    }
    for (const NormalsPath path : kBothPaths) {
      const NormalImage out = estimate(config, k, path, depth);
      std::size_t wrong = 0;
      for (int v = 0; v < k.height_px; ++v) {
        for (int u = 0; u < k.width_px; ++u) {
          const int along = vertical_edge ? u : v;
          const int split = vertical_edge ? 160 : 120;
          const bool expect_normal = along < split - 5 || along > split + 4;
          const Eigen::Vector3f& n = out.normals[index(k, u, v)];
          if (expect_normal != finite(n)) ++wrong;
          if (expect_normal && finite(n) && angle_deg(n.cast<double>(), {0, 0, -1}) > 0.1) ++wrong;
        }
      }
      INFO(path_name(path) << (vertical_edge ? " vertical edge" : " horizontal edge"));
      CHECK(wrong == 0);
    }
  }
}

TEST_CASE("normals: line-like windows give no normal", "[normals]") {
  const Intrinsics k = Intrinsics::kinect_default(320, 240);
  NormalsConfig config = every_window();
  config.min_half_window_px = 3;
  config.max_half_window_px = 3;
  config.min_valid_fraction = 0.05;
  const Plane wall = plane_through(rotated_facing({1, 0, 0}, 20.0), {0.0, 0.0, 2.0});
  const DepthImage full = test::render_plane(wall, k);
  for (const int rows : {1, 2}) {
    DepthImage depth;
    depth.resize(k.width_px, k.height_px);
    for (int v = 100; v < 100 + rows; ++v) {
      for (int u = 0; u < k.width_px; ++u) depth.depth_m[index(k, u, v)] = full.depth_m[index(k, u, v)];
    }
    for (const NormalsPath path : kBothPaths) {
      const NormalImage out = estimate(config, k, path, depth);
      std::size_t with_normal = 0;
      double max_angle = 0.0;
      for (int u = 0; u < k.width_px; ++u) {
        const std::size_t i = index(k, u, 100);
        if (!finite(out.normals[i])) continue;
        ++with_normal;
        max_angle = std::max(max_angle, angle_deg(out.normals[i].cast<double>(), wall.normal));
      }
      INFO(path_name(path) << " rows " << rows);
      if (rows == 1) {
        CHECK(with_normal == 0);  // all points on one line
      } else {
        CHECK(with_normal == static_cast<std::size_t>(k.width_px));
        CHECK(max_angle <= 1.0);
      }
    }
  }
}

TEST_CASE("normals: every normal is oriented towards the camera", "[normals]") {
  // Planes given with normals pointing away from the camera, and two side
  // walls whose camera-facing normals point in opposite directions.
  const Intrinsics k = Intrinsics::kinect_default(320, 240);
  const NormalsConfig config = every_window();
  const Plane away = plane_through(Eigen::Vector3d(0.2, -0.3, 1.0), {0.0, 0.0, 2.0});
  DepthImage walls;
  walls.resize(k.width_px, k.height_px);
  const Plane left = plane_through({1, 0, 0}, {-1.0, 0.0, 0.0});
  const Plane right = plane_through({-1, 0, 0}, {1.0, 0.0, 0.0});
  for (int v = 0; v < k.height_px; ++v) {
    for (int u = 0; u < k.width_px; ++u) {
      const double zl = test::plane_depth(left, k, u, v);
      const double zr = test::plane_depth(right, k, u, v);
      double z = zl > 0.0 && (zr <= 0.0 || zl < zr) ? zl : zr;
      walls.depth_m[index(k, u, v)] = static_cast<float>(z);
    }
  }
  for (const NormalsPath path : kBothPaths) {
    INFO(path_name(path));
    const DepthImage depth = test::render_plane(away, k);
    const NormalImage out = estimate(config, k, path, depth);
    std::size_t flipped = 0;
    std::size_t with_normal = 0;
    for (const auto& n : out.normals) {
      if (!finite(n)) continue;
      ++with_normal;
      if (angle_deg(n.cast<double>(), -away.normal) < 1.0) ++flipped;
    }
    CHECK(with_normal > depth.pixel_count() / 2);
    CHECK(flipped == with_normal);

    const NormalImage side = estimate(config, k, path, walls);
    std::size_t facing_right = 0;
    std::size_t facing_left = 0;
    std::size_t towards = 0;
    for (std::size_t i = 0; i < side.normals.size(); ++i) {
      if (!finite(side.normals[i])) continue;
      const Eigen::Vector3d n = side.normals[i].cast<double>();
      towards += n.dot(side.points_m[i].cast<double>()) < 0.0 ? 1 : 0;
      facing_right += angle_deg(n, {1, 0, 0}) < 1.0 ? 1 : 0;
      facing_left += angle_deg(n, {-1, 0, 0}) < 1.0 ? 1 : 0;
    }
    CHECK(facing_right > 1000);
    CHECK(facing_left > 1000);
    CHECK(towards == facing_left + facing_right);
  }
}

namespace {

// Direct PCA over the window the estimator documents for pixel (u, v):
// half window round(clamp(0.5 window_m fx / z)), clipped, unquantised points.
struct WindowPca {
  Eigen::Vector3d normal;
  double l1_over_l2 = 1.0;
};

WindowPca brute_force_pca(const DepthImage& depth, const Intrinsics& k, const NormalsConfig& c, int u, int v) {
  const double z = depth.at(u, v);
  double q = 0.5 * c.window_m * k.fx_px / z;
  q = std::clamp(q, static_cast<double>(c.min_half_window_px), static_cast<double>(c.max_half_window_px));
  const int half = static_cast<int>(q + 0.5);
  std::vector<Eigen::Vector3d> pts;
  for (int y = std::max(v - half, 0); y <= std::min(v + half, k.height_px - 1); ++y) {
    for (int x = std::max(u - half, 0); x <= std::min(u + half, k.width_px - 1); ++x) {
      const float zz = depth.at(x, y);
      if (has_depth(c, zz)) pts.push_back(test::pixel_ray(k, x, y) * static_cast<double>(zz));
    }
  }
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) cov += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(cov);
  return {solver.eigenvectors().col(0), solver.eigenvalues()(0) / solver.eigenvalues()(1)};
}

}  // namespace

TEST_CASE("normals: the AVX2 path matches the scalar reference on a noisy scene with steps", "[normals][simd]") {
  const test::FloorBoxScene scene;
  const NormalsConfig config = every_window();
  // 203 x 157: a width that is not a multiple of the 8-pixel SIMD step.
  for (const Intrinsics& k : {Intrinsics::kinect_default(640, 480), Intrinsics::kinect_default(320, 240),
                              Intrinsics::kinect_default(203, 157)}) {
    INFO(k.width_px << "x" << k.height_px);
    const DepthImage depth = scene.render(k, /*noisy=*/true, /*hole_fraction=*/0.03);
    // The direct PCA is slow; check angles on a sparse grid of pixels.
    const int stride = k.width_px >= 640 ? 3 : 1;
    NormalEstimator scalar(config, k, NormalsPath::kScalar);
    NormalEstimator simd(config, k, NormalsPath::kSimd);
    if (simd.path() != NormalsPath::kSimd) WARN("CPU without AVX2/FMA: comparing the scalar path with itself");
    NormalImage a;
    NormalImage b;
    scalar.compute(depth, a);
    simd.compute(depth, b);

    std::size_t mask_mismatch = 0;
    std::size_t point_mismatch = 0;
    std::size_t with_normal = 0;
    std::size_t well_conditioned = 0;
    std::size_t simd_off = 0;
    std::size_t scalar_off = 0;
    double max_simd_angle = 0.0;
    double max_scalar_angle = 0.0;
    std::size_t no_normal_with_depth = 0;
    for (int v = 0; v < k.height_px; ++v) {
      for (int u = 0; u < k.width_px; ++u) {
        const std::size_t i = index(k, u, v);
        for (int c = 0; c < 3; ++c) {
          const float pa = a.points_m[i][c];
          const float pb = b.points_m[i][c];
          if (!(pa == pb || (std::isnan(pa) && std::isnan(pb)))) ++point_mismatch;
        }
        if (finite(a.normals[i]) != finite(b.normals[i])) ++mask_mismatch;
        if (!finite(a.normals[i]) || !finite(b.normals[i])) {
          no_normal_with_depth += finite(a.points_m[i]) ? 1 : 0;
          continue;
        }
        ++with_normal;
        if (u % stride != 0 || v % stride != 0) continue;
        const WindowPca pca = brute_force_pca(depth, k, config, u, v);
        if (pca.l1_over_l2 > 0.3) continue;
        ++well_conditioned;
        const Eigen::Vector3d na = a.normals[i].cast<double>();
        const double simd_angle = angle_deg(na, b.normals[i].cast<double>());
        const double scalar_angle = std::min(angle_deg(na, pca.normal), angle_deg(na, -pca.normal));
        max_simd_angle = std::max(max_simd_angle, simd_angle);
        max_scalar_angle = std::max(max_scalar_angle, scalar_angle);
        simd_off += simd_angle > 0.5 ? 1 : 0;
        scalar_off += scalar_angle > 0.5 ? 1 : 0;
      }
    }
    INFO("normals " << with_normal << ", well conditioned " << well_conditioned << ", max angle simd-scalar "
                    << max_simd_angle << " deg, scalar-direct PCA " << max_scalar_angle << " deg");
    CHECK(mask_mismatch == 0);
    CHECK(point_mismatch == 0);
    // The scene has steps, holes and noise: plenty of pixels lose their normal,
    // but most keep one, and most of those are well conditioned.
    CHECK(no_normal_with_depth > depth.pixel_count() / 50);
    CHECK(with_normal > depth.pixel_count() / 2);
    CHECK(well_conditioned > with_normal / static_cast<std::size_t>(2 * stride * stride));
    CHECK(simd_off == 0);
    CHECK(scalar_off == 0);
  }
}

TEST_CASE("normals: unsupported configurations and inputs are rejected", "[normals]") {
  const Intrinsics k = Intrinsics::kinect_default(640, 480);
  const auto rejects = [&k](const NormalsConfig& c) { CHECK_THROWS_AS(NormalEstimator(c, k), std::invalid_argument); };
  NormalsConfig c;
  c.max_half_window_px = kMaxSupportedHalfWindowPx + 1;
  rejects(c);
  c = {};
  c.min_half_window_px = 0;
  rejects(c);
  c = {};
  c.min_half_window_px = 6;
  c.max_half_window_px = 5;
  rejects(c);
  c = {};
  c.max_depth_m = kMaxSupportedDepthM + 0.5;
  rejects(c);
  c = {};
  c.min_depth_m = 0.0;
  rejects(c);
  c = {};
  c.window_m = std::numeric_limits<double>::quiet_NaN();
  rejects(c);
  c = {};
  c.min_valid_fraction = 1.5;
  rejects(c);
  c = {};
  c.discontinuity_jump_m_at_1m = -1.0;
  rejects(c);

  // The hard limits themselves are exact and accepted.
  c = {};
  c.max_depth_m = kMaxSupportedDepthM;
  c.max_half_window_px = kMaxSupportedHalfWindowPx;
  CHECK_NOTHROW(NormalEstimator(c, k));
  CHECK_THROWS_AS(NormalEstimator(NormalsConfig{}, Intrinsics::kinect_default(800, 600)), std::invalid_argument);
  // A very wide field of view would break exactness at 10 m.
  Intrinsics wide = k;
  wide.fx_px = 100.0;
  CHECK_THROWS_AS(NormalEstimator(c, wide), std::invalid_argument);

  NormalEstimator estimator(NormalsConfig{}, k);
  DepthImage wrong;
  wrong.resize(320, 240);
  NormalImage out;
  CHECK_THROWS_AS(estimator.compute(wrong, out), std::invalid_argument);
  DepthImage truncated;
  truncated.resize(640, 480);
  truncated.depth_m.pop_back();
  CHECK_THROWS_AS(estimator.compute(truncated, out), std::invalid_argument);
}

TEST_CASE("normals: images narrower than one SIMD step use the scalar path", "[normals]") {
  Intrinsics k = Intrinsics::kinect_default(640, 480);
  k.width_px = 7;
  k.cx_px = 3.0;
  NormalEstimator narrow(NormalsConfig{}, k, NormalsPath::kSimd);
  CHECK(narrow.path() == NormalsPath::kScalar);
  NormalEstimator scalar(NormalsConfig{}, Intrinsics::kinect_default(320, 240), NormalsPath::kScalar);
  CHECK(scalar.path() == NormalsPath::kScalar);
  const Plane plane = plane_through(rotated_facing({0, 1, 0}, 30.0), {0.0, 0.0, 2.0});
  const DepthImage depth = test::render_plane(plane, k);
  NormalImage out;
  narrow.compute(depth, out);
  const PlaneCheck r = check_plane(plane, k, NormalsConfig{}, depth, out);
  CHECK(r.with_normal == depth.pixel_count());
  CHECK(r.max_angle_deg <= 1.0);
}

TEST_CASE("normals: a moved estimator keeps working", "[normals]") {
  const Intrinsics k = Intrinsics::kinect_default(320, 240);
  const Plane plane = plane_through(rotated_facing({0, 1, 0}, 30.0), {0.0, 0.0, 2.0});
  const DepthImage depth = test::render_plane(plane, k);
  NormalEstimator first(NormalsConfig{}, k);
  NormalEstimator moved(std::move(first));
  NormalImage out;
  moved.compute(depth, out);
  const PlaneCheck r = check_plane(plane, k, NormalsConfig{}, depth, out);
  CHECK(r.with_normal > depth.pixel_count() * 9 / 10);
  CHECK(r.max_angle_deg <= 1.0);
}

}  // namespace travd
