// The kernel's two builds (AVX2, and the same source built for AVX-512VL,
// which kSimd picks on an AVX-512 CPU) must give the same points and normals
// bit for bit; both must match the scalar reference's validity mask. Inputs:
// random depth (noise, holes, jumps, out-of-range values) and the scene with
// steps, at widths that are and are not a multiple of 8.

#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <random>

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

// Piecewise-smooth random depth: tilted patches 0.3-6 m (beyond both depth
// bounds) with noise, 5 % holes and the odd NaN or infinity.
DepthImage random_depth(const Intrinsics& k, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  DepthImage d;
  d.resize(k.width_px, k.height_px);
  const int patch = 8 + static_cast<int>(seed % 40);
  for (int v = 0; v < k.height_px; ++v) {
    for (int u = 0; u < k.width_px; ++u) {
      std::mt19937 cell(seed * 7919u + static_cast<unsigned>((v / patch) * 1000 + u / patch));
      std::uniform_real_distribution<double> c(0.0, 1.0);
      const double z0 = 0.3 + 5.7 * c(cell);
      const double z = z0 * (1.0 + 0.004 * (u % patch) * (c(cell) - 0.5) + 0.004 * (v % patch) * (c(cell) - 0.5));
      double value = z + 0.0015 * z * z * (unit(rng) - 0.5);
      const double r = unit(rng);
      if (r < 0.05) value = 0.0;
      if (r > 0.999) value = r > 0.9995 ? std::nan("") : INFINITY;
      d.depth_m[static_cast<std::size_t>(v * k.width_px + u)] = static_cast<float>(value);
    }
  }
  return d;
}

bool same_bits(const NormalImage& a, const NormalImage& b) {
  return std::memcmp(a.points_m.data(), b.points_m.data(), a.points_m.size() * sizeof(a.points_m[0])) == 0 &&
         std::memcmp(a.normals.data(), b.normals.data(), a.normals.size() * sizeof(a.normals[0])) == 0;
}

std::size_t mask_mismatches(const NormalImage& a, const NormalImage& b) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < a.normals.size(); ++i) {
    n += std::isfinite(a.normals[i].x()) != std::isfinite(b.normals[i].x()) ? 1 : 0;
  }
  return n;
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
      const DepthImage depth = trial == 0 ? scene.render(k, true, 0.03, seed) : random_depth(k, seed);
      const NormalImage best = estimate(k, NormalsPath::kSimd, depth);
      const NormalImage avx2 = estimate(k, NormalsPath::kAvx2, depth);
      const NormalImage scalar = estimate(k, NormalsPath::kScalar, depth);
      CHECK(same_bits(best, avx2));
      CHECK(mask_mismatches(best, scalar) == 0);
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
