// FramePool: slots and the fewer normals buffers that travel with them from
// the normals stage to the label stage (frame_pool.hpp).
#include <catch2/catch.hpp>

#include <atomic>
#include <cstdint>
#include <set>
#include <thread>
#include <vector>

#include "daemon/frame_pool.hpp"

using travd::Intrinsics;
using travd::daemon::FramePool;

namespace {

Intrinsics camera() {
  Intrinsics k;
  k.width_px = 64;
  k.height_px = 48;
  k.fx_px = k.fy_px = 52.5;
  k.cx_px = 31.5;
  k.cy_px = 23.5;
  return k;
}

}  // namespace

TEST_CASE("frame pool: every slot once, then none until one is released", "[daemon][frame_pool]") {
  FramePool pool(5, camera(), 100);
  std::set<std::uint16_t> claimed;
  for (int i = 0; i < 5; ++i) {
    const auto index = pool.claim();
    REQUIRE(index);
    claimed.insert(*index);
    CHECK(pool.slot(*index).depth.depth_m.size() == 64u * 48u);
    CHECK(pool.normals_of(*index) == nullptr);  // slots carry no normal image of their own
  }
  CHECK(claimed.size() == 5);
  CHECK(pool.in_flight() == 5);
  CHECK_FALSE(pool.claim());
  pool.release(3);
  CHECK(pool.claim() == std::optional<std::uint16_t>(3));
}

TEST_CASE("frame pool: two normals buffers, attached to a slot and freed with it", "[daemon][frame_pool]") {
  FramePool pool(8, camera(), 100);
  REQUIRE(pool.normals_buffers() == FramePool::kNormalsBuffers);
  static_assert(FramePool::kNormalsBuffers >= 2, "the checks below release two attached buffers");
  std::vector<std::uint16_t> slots;
  std::set<const travd::NormalImage*> images;
  for (std::size_t i = 0; i < FramePool::kNormalsBuffers; ++i) {
    const auto slot = pool.claim();
    const auto buffer = pool.claim_normals();
    REQUIRE(slot);
    REQUIRE(buffer);
    pool.attach_normals(*slot, *buffer);
    const travd::NormalImage* image = pool.normals_of(*slot);
    REQUIRE(image != nullptr);
    CHECK(image->points_m.size() == 64u * 48u);
    CHECK(image->normals.size() == 64u * 48u);
    images.insert(image);
    slots.push_back(*slot);
  }
  CHECK(images.size() == FramePool::kNormalsBuffers);  // distinct images
  CHECK(pool.normals_in_use() == FramePool::kNormalsBuffers);
  CHECK_FALSE(pool.claim_normals());  // all out, though six slots are free

  // The label stage's early release: the slot keeps going without its buffer.
  pool.release_normals(slots[0]);
  CHECK(pool.normals_of(slots[0]) == nullptr);
  CHECK(pool.normals_in_use() == FramePool::kNormalsBuffers - 1);
  pool.release_normals(slots[0]);  // nothing attached: no effect
  CHECK(pool.normals_in_use() == FramePool::kNormalsBuffers - 1);

  // A frame dropped on the way: releasing the slot frees its buffer.
  pool.release(slots[1]);
  CHECK(pool.normals_in_use() == FramePool::kNormalsBuffers - 2);
  CHECK(pool.in_flight() == FramePool::kNormalsBuffers - 1);

  // A claimed buffer never attached (a stage stopping) goes back too.
  const auto spare = pool.claim_normals();
  REQUIRE(spare);
  pool.release_normals_buffer(*spare);
  CHECK(pool.normals_in_use() == FramePool::kNormalsBuffers - 2);
}

TEST_CASE("frame pool: buffers released by another thread come back, none twice", "[daemon][frame_pool]") {
  // The normals thread claims and attaches, a second thread (the label stage,
  // or whoever drops the frame) releases; every claimed buffer is held by one
  // slot only. No timing: the claimer retries until it has done its count.
  FramePool pool(8, camera(), 100);
  constexpr int kFrames = 20000;
  std::atomic<int> handed{-1};  // slot index handed to the releaser, -1 = none
  std::atomic<bool> twice{false};
  std::thread releaser([&] {
    int released = 0;
    while (released < kFrames) {
      const int slot = handed.exchange(-1, std::memory_order_acq_rel);
      if (slot < 0) {
        std::this_thread::yield();
        continue;
      }
      const auto index = static_cast<std::uint16_t>(slot);
      if (pool.normals_of(index) == nullptr) twice = true;
      if (released % 2 == 0) {
        pool.release_normals(index);
        pool.release(index);
      } else {
        pool.release(index);  // frees the buffer with the slot
      }
      ++released;
    }
  });
  int sent = 0;
  while (sent < kFrames) {
    const auto slot = pool.claim();
    const auto buffer = slot ? pool.claim_normals() : std::nullopt;
    if (!slot || !buffer) {
      if (slot) pool.release(*slot);
      std::this_thread::yield();
      continue;
    }
    pool.attach_normals(*slot, *buffer);
    int expected = -1;
    while (!handed.compare_exchange_weak(expected, *slot, std::memory_order_acq_rel)) {
      expected = -1;
      std::this_thread::yield();
    }
    ++sent;
  }
  releaser.join();
  CHECK_FALSE(twice);
  CHECK(pool.in_flight() == 0);
  CHECK(pool.normals_in_use() == 0);
}
