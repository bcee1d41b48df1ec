// compute() must not allocate once the output is sized: counted by replacing
// the global allocation functions for this test binary.

#include <atomic>
#include <catch2/catch.hpp>
#include <cstdlib>
#include <new>

#include "normals/depth_scenes.hpp"
#include "normals/normals.hpp"

namespace {
std::atomic<long> g_allocations{0};

void* counted_alloc(std::size_t size, std::size_t alignment) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (size == 0) size = 1;
  void* p = nullptr;
  if (alignment <= alignof(std::max_align_t)) {
    p = std::malloc(size);
  } else {
    p = std::aligned_alloc(alignment, (size + alignment - 1) / alignment * alignment);
  }
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
}  // namespace

// Every replaceable form, so nothing pairs our free() with another allocator
// (the array forms would forward here by default, but sanitizers replace them).
void* operator new(std::size_t size) { return counted_alloc(size, alignof(std::max_align_t)); }
void* operator new[](std::size_t size) { return counted_alloc(size, alignof(std::max_align_t)); }
void* operator new(std::size_t size, std::align_val_t a) { return counted_alloc(size, static_cast<std::size_t>(a)); }
void* operator new[](std::size_t size, std::align_val_t a) { return counted_alloc(size, static_cast<std::size_t>(a)); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return counted_alloc(size, alignof(std::max_align_t));
  } catch (const std::bad_alloc&) {
    return nullptr;
  }
}
void* operator new[](std::size_t size, const std::nothrow_t& tag) noexcept { return operator new(size, tag); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }

namespace travd {

TEST_CASE("normals: compute does not allocate after the first call", "[normals][alloc]") {
  const Intrinsics k = Intrinsics::kinect_default(640, 480);
  const test::FloorBoxScene scene;
  const DepthImage first = scene.render(k, true, 0.02, 1);
  const DepthImage second = scene.render(k, true, 0.02, 2);
  for (const NormalsPath path : {NormalsPath::kScalar, NormalsPath::kSimd}) {
    INFO((path == NormalsPath::kScalar ? "scalar" : "simd"));
    const long before_construction = g_allocations.load();
    NormalEstimator estimator(NormalsConfig{}, k, path);
    REQUIRE(g_allocations.load() > before_construction);  // the counter works

    NormalImage out;
    estimator.compute(first, out);
    const Eigen::Vector3f* points = out.points_m.data();
    const Eigen::Vector3f* normals = out.normals.data();
    const long before = g_allocations.load();
    estimator.compute(second, out);
    estimator.compute(first, out);
    const long after = g_allocations.load();
    CHECK(after == before);
    CHECK(out.points_m.data() == points);
    CHECK(out.normals.data() == normals);

    // An output sized up front is never reallocated, not even on the first call.
    NormalImage presized;
    presized.resize(k.width_px, k.height_px);
    const long before_presized = g_allocations.load();
    estimator.compute(second, presized);
    CHECK(g_allocations.load() == before_presized);
  }
}

}  // namespace travd
