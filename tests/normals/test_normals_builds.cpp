// The kernel's two builds (AVX2, and the same source built for AVX-512VL,
// which kSimd picks on an AVX-512 CPU) must give the same points and normals
// bit for bit; both must match the scalar reference's validity mask. Inputs:
// random depth (noise, holes, jumps, out-of-range values) and the scene with
// steps, at widths that are and are not a multiple of 8.

#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>

#include "core/cpu_features.hpp"
#include "normals/depth_scenes.hpp"
#include "normals/normals.hpp"

namespace travd {
namespace {

NormalImage estimate(const Intrinsics& k, NormalsPath path, const DepthImage& depth) {
  NormalEstimator estimator(NormalsConfig{}, k, path);
  NormalImage out;
  estimator.compute(depth, out);
  return out;
}

bool same_bits(const NormalImage& a, const NormalImage& b) {
  return std::memcmp(a.points_m.data(), b.points_m.data(), a.points_m.size() * sizeof(a.points_m[0])) == 0 &&
         std::memcmp(a.normals.data(), b.normals.data(), a.normals.size() * sizeof(a.normals[0])) == 0;
}

}  // namespace

TEST_CASE("normals: the AVX-512VL build of the kernel equals the AVX2 build bit for bit", "[normals][simd]") {
  if (!cpu_has_avx512vl()) WARN("CPU without AVX-512VL: kSimd runs the AVX2 build, compared with itself");
  const test::FloorBoxScene scene;
  unsigned seed = 1;
  for (const Intrinsics& k : {Intrinsics::kinect_default(640, 480), Intrinsics::kinect_default(203, 157),
                              Intrinsics::kinect_default(8, 31)}) {
    INFO(k.width_px << "x" << k.height_px);
    for (int trial = 0; trial < 4; ++trial, ++seed) {
      INFO("seed " << seed);
      const DepthImage depth = trial == 0 ? scene.render(k, true, 0.03, seed) : test::random_depth(k, seed);
      const NormalImage best = estimate(k, NormalsPath::kSimd, depth);
      const NormalImage avx2 = estimate(k, NormalsPath::kAvx2, depth);
      const NormalImage scalar = estimate(k, NormalsPath::kScalar, depth);
      CHECK(same_bits(best, avx2));
      CHECK(test::mask_mismatches(best, scalar) == 0);
    }
  }
}

TEST_CASE("normals: kAvx2 reports itself, or the scalar path where it cannot run", "[normals]") {
  const Intrinsics wide = Intrinsics::kinect_default(64, 48);
  Intrinsics narrow = Intrinsics::kinect_default(640, 480);
  narrow.width_px = 7;
  narrow.cx_px = 3.0;
  const NormalsPath expected = cpu_has_avx2_fma() ? NormalsPath::kAvx2 : NormalsPath::kScalar;
  CHECK(NormalEstimator(NormalsConfig{}, wide, NormalsPath::kAvx2).path() == expected);
  CHECK(NormalEstimator(NormalsConfig{}, narrow, NormalsPath::kAvx2).path() == NormalsPath::kScalar);
}

}  // namespace travd
