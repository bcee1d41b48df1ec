// The odometry's own small-support normals (local_normals.hpp): a plane's
// normal recovered exactly, a depth jump refused within the window and not
// beyond it, the half window from the metric window, missing depth.
#include <catch2/catch.hpp>

#include <cmath>
#include <functional>

#include "odometry/local_normals.hpp"

namespace {

using travd::Intrinsics;
using travd::LocalNormals;
using travd::NormalImage;

Intrinsics kinect() { return Intrinsics::kinect_default(640, 480); }  // f = 525 px

// The points image of the surface depth(ray) along each pixel's ray (z = 1).
NormalImage points_image(const Intrinsics& k, const std::function<float(const Eigen::Vector3f&, int u)>& depth) {
  NormalImage image;
  image.resize(k.width_px, k.height_px);
  for (int v = 0; v < k.height_px; ++v) {
    for (int u = 0; u < k.width_px; ++u) {
      const Eigen::Vector3f ray(static_cast<float>((u - k.cx_px) / k.fx_px),
                                static_cast<float>((v - k.cy_px) / k.fy_px), 1.0f);
      const float z = depth(ray, u);
      const auto i = static_cast<std::size_t>(v * k.width_px + u);
      image.points_m[i] = z > 0.0f ? Eigen::Vector3f(ray * z)
                                   : Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
    }
  }
  return image;
}

// The plane n . p = -d (d > 0: n faces the camera).
NormalImage plane_image(const Intrinsics& k, const Eigen::Vector3f& n, float d) {
  return points_image(k, [&](const Eigen::Vector3f& ray, int) { return -d / n.dot(ray); });
}

}  // namespace

TEST_CASE("local normals: the half window follows the metric window", "[odometry][normals]") {
  const LocalNormals normals(kinect(), 0.03, 0.03);
  CHECK(normals.enabled());
  CHECK_FALSE(LocalNormals(kinect(), 0.0, 0.03).enabled());
  // r = round(0.5 * 0.03 * 525 / z), clamped to [1, 16].
  CHECK(normals.half_window_px(1.0f) == 8);   // 7.875
  CHECK(normals.half_window_px(2.0f) == 4);   // 3.94
  CHECK(normals.half_window_px(0.5f) == 16);  // 15.75
  CHECK(normals.half_window_px(0.3f) == 16);  // 26, capped
  CHECK(normals.half_window_px(5.0f) == 2);   // 1.575
  CHECK(normals.half_window_px(20.0f) == 1);  // 0.39, at least 1
  CHECK(LocalNormals(kinect(), 0.015, 0.03).half_window_px(1.0f) == 4);  // 3.94
}

TEST_CASE("local normals: a tilted plane's normal is recovered exactly", "[odometry][normals]") {
  const Intrinsics k = kinect();
  const Eigen::Vector3f n = Eigen::Vector3f(0.3f, -0.4f, -1.0f).normalized();
  const NormalImage image = plane_image(k, n, 1.2f);
  for (const double window_m : {0.015, 0.03, 0.06}) {
    LocalNormals normals(k, window_m, 0.03);
    normals.prepare(image);
    // Inside, near the borders (window clipped), in the corners, and an odd
    // pixel (read at the even one before it).
    for (const auto& [u, v] : {std::pair{320, 240}, {100, 50}, {600, 400}, {0, 0}, {638, 478}, {2, 240}, {320, 478},
                               {101, 51}}) {
      const Eigen::Vector3f got = normals.at(u, v);
      INFO("window " << window_m << " pixel " << u << ", " << v << " normal " << got.transpose());
      REQUIRE(got.allFinite());
      CHECK(std::abs(got.norm() - 1.0f) < 1e-5f);
      CHECK(got.dot(n) > 1.0f - 1e-6f);  // within 0.08 deg, and facing the camera
    }
  }
}

TEST_CASE("local normals: a depth jump refuses the normals whose window spans it, no others", "[odometry][normals]") {
  const Intrinsics k = kinect();
  // A wall at 1.0 m left of column 320, one at 1.2 m from it on: 0.2 m > 0.03 m.
  const NormalImage image =
      points_image(k, [](const Eigen::Vector3f&, int u) { return u < 320 ? 1.0f : 1.2f; });
  LocalNormals normals(k, 0.03, 0.03);
  normals.prepare(image);
  REQUIRE(normals.half_window_px(1.0f) == 8);
  REQUIRE(normals.half_window_px(1.2f) == 7);  // 6.56: 6 px on the even grid
  // The even pixels 318 and 320 jump: both are edge points. A window reaches
  // r (8) px on the near side and 6 px on the far side; one grid step further
  // out it does not.
  const Eigen::Vector3f facing(0.0f, 0.0f, -1.0f);
  CHECK_FALSE(normals.at(318 - 8, 240).allFinite());
  CHECK(normals.at(318 - 10, 240).isApprox(facing, 1e-6f));
  CHECK_FALSE(normals.at(320 + 6, 240).allFinite());
  CHECK(normals.at(320 + 8, 240).isApprox(facing, 1e-6f));
  // A larger threshold takes the jump for a steep surface.
  LocalNormals lenient(k, 0.03, 0.5);
  lenient.prepare(image);
  CHECK(lenient.at(318, 240).allFinite());

  // A steep but continuous plane (70 deg from the view axis) keeps its normals.
  const Eigen::Vector3f steep = Eigen::Vector3f(std::sin(1.22f), 0.0f, -std::cos(1.22f)).normalized();
  const NormalImage steep_image = plane_image(k, steep, 0.5f);  // prepare() keeps a reference
  normals.prepare(steep_image);
  const Eigen::Vector3f got = normals.at(320, 240);
  REQUIRE(got.allFinite());
  CHECK(got.dot(steep) > 1.0f - 1e-5f);
}

TEST_CASE("local normals: missing depth at the centre or in most taps gives none", "[odometry][normals]") {
  const Intrinsics k = kinect();
  LocalNormals normals(k, 0.03, 0.03);
  // Depth on every 8th column left of 330, on all from there.
  const NormalImage image =
      points_image(k, [](const Eigen::Vector3f&, int u) { return u % 8 == 0 || u >= 330 ? 1.0f : 0.0f; });
  normals.prepare(image);
  CHECK_FALSE(normals.at(322, 240).allFinite());  // no depth at the centre
  // At (320, 240), r = 8: the even columns 312..328, depth in 312, 320 and
  // 328 only: 3 of 9 < 0.6.
  CHECK_FALSE(normals.at(320, 240).allFinite());
  // At (340, 240) every grid point has depth.
  CHECK(normals.at(340, 240).allFinite());
}

TEST_CASE("local normals: in the stage's gaps, the gaps-only mode gives the own normals",
          "[odometry][normals]") {
  const Intrinsics k = kinect();
  // A ripple with a jump: normals vary and some are refused. The image has
  // no stage normals at all (every pixel a gap).
  const NormalImage image = points_image(k, [](const Eigen::Vector3f& ray, int u) {
    return 1.0f + 0.05f * std::sin(9.0f * ray.x()) + 0.1f * std::cos(7.0f * ray.y()) + (u > 400 ? 0.3f : 0.0f);
  });
  LocalNormals integral(k, 0.02, 0.03);
  LocalNormals gaps(k, 0.02, 0.03, 16, 90.0);
  integral.prepare(image);
  gaps.prepare(image);
  int finite = 0, refused = 0;
  for (int v = 0; v < k.height_px; v += 3) {
    for (int u = 0; u < k.width_px; u += 3) {
      const Eigen::Vector3f want = integral.at(u, v);
      const Eigen::Vector3f got = gaps.at(u, v);
      INFO("pixel " << u << ", " << v << " integral " << want.transpose() << " gaps only " << got.transpose());
      REQUIRE(got.allFinite() == want.allFinite());
      if (got.allFinite()) {
        CHECK(got == want);
        ++finite;
      } else {
        ++refused;
      }
    }
  }
  CHECK(finite > 10000);
  CHECK(refused > 100);  // the jump's band and the image's rim
}

TEST_CASE("local normals: the normals stage's normal is kept where it agrees, the own one elsewhere",
          "[odometry][normals]") {
  const Intrinsics k = kinect();
  const Eigen::Vector3f n = Eigen::Vector3f(0.3f, -0.4f, -1.0f).normalized();
  NormalImage image = plane_image(k, n, 1.2f);
  // The "stage's" normals: the plane's, turned by 3 deg left of column 320
  // and by 12 deg from it on (as a wide window blending two faces would).
  const Eigen::Matrix3f small_turn = Eigen::AngleAxisf(3.0f * 3.14159265f / 180.0f, Eigen::Vector3f::UnitY()).matrix();
  const Eigen::Matrix3f large_turn = Eigen::AngleAxisf(12.0f * 3.14159265f / 180.0f, Eigen::Vector3f::UnitY()).matrix();
  for (int v = 0; v < k.height_px; ++v) {
    for (int u = 0; u < k.width_px; ++u) {
      image.normals[static_cast<std::size_t>(v * k.width_px + u)] = (u < 320 ? small_turn : large_turn) * n;
    }
  }
  image.normals[static_cast<std::size_t>(100 * k.width_px + 100)] = Eigen::Vector3f::Constant(NAN);
  LocalNormals hybrid(k, 0.02, 0.03, 16, 6.0);
  hybrid.prepare(image);
  CHECK(hybrid.at(200, 240) == small_turn * n);  // within 6 deg: the stage's
  CHECK(hybrid.at(500, 240).dot(n) > 1.0f - 1e-6f);  // 12 deg off: the own (the plane's)
  CHECK(hybrid.at(100, 100).dot(n) > 1.0f - 1e-6f);  // the stage has none: the own
  LocalNormals own(k, 0.02, 0.03);  // 0: the own everywhere
  own.prepare(image);
  CHECK(own.at(200, 240).dot(n) > 1.0f - 1e-6f);
  LocalNormals gaps_only(k, 0.02, 0.03, 16, 90.0);  // the stage's wherever it has one
  gaps_only.prepare(image);
  CHECK(gaps_only.at(500, 240) == large_turn * n);
  CHECK(gaps_only.at(100, 100).dot(n) > 1.0f - 1e-6f);
}
