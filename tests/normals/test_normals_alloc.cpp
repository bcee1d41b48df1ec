// compute() must not allocate once the output is sized: counted by replacing
// the global allocation functions for this test binary.

#include <atomic>
#include <catch2/catch.hpp>
#include <cstdlib>
#include <new>

#include "normals/depth_scenes.hpp"
#include "normals/normals.hpp"
#include "support/counting_allocator.hpp"

namespace travd {

TEST_CASE("normals: compute does not allocate after the first call", "[normals][alloc]") {
  const Intrinsics k = Intrinsics::kinect_default(640, 480);
  const test::FloorBoxScene scene;
  const DepthImage first = scene.render(k, true, 0.02, 1);
  const DepthImage second = scene.render(k, true, 0.02, 2);
  for (const NormalsPath path : {NormalsPath::kScalar, NormalsPath::kSimd}) {
    INFO((path == NormalsPath::kScalar ? "scalar" : "simd"));
    const long before_construction = test::allocation_count();
    NormalEstimator estimator(NormalsConfig{}, k, path);
    REQUIRE(test::allocation_count() > before_construction);  // the counter works

    NormalImage out;
    estimator.compute(first, out);
    const Eigen::Vector3f* points = out.points_m.data();
    const Eigen::Vector3f* normals = out.normals.data();
    const long before = test::allocation_count();
    estimator.compute(second, out);
    estimator.compute(first, out);
    const long after = test::allocation_count();
    CHECK(after == before);
    CHECK(out.points_m.data() == points);
    CHECK(out.normals.data() == normals);

    // An output sized up front is never reallocated, not even on the first call.
    NormalImage presized;
    presized.resize(k.width_px, k.height_px);
    const long before_presized = test::allocation_count();
    estimator.compute(second, presized);
    CHECK(test::allocation_count() == before_presized);
  }
}

}  // namespace travd
