#include "daemon/frame_pool.hpp"

#include <algorithm>
#include <stdexcept>

namespace travd::daemon {

const char* to_string(Stage stage) {
  switch (stage) {
    case Stage::kAcquire: return "acquire";
    case Stage::kNormals: return "normals";
    case Stage::kLabel: return "label";
    case Stage::kFuse: return "fuse";
  }
  return "?";
}

FramePool::FramePool(std::size_t slots, const Intrinsics& intrinsics, std::size_t max_columns)
    : owners_(std::make_unique<Owner[]>(slots)) {
  if (slots == 0 || slots > kMaxSlots) throw std::invalid_argument("FramePool: 1..64 slots");
  slots_.reserve(slots);
  const auto pixels = static_cast<std::size_t>(intrinsics.width_px) * static_cast<std::size_t>(intrinsics.height_px);
  for (std::size_t i = 0; i < slots; ++i) {
    auto slot = std::make_unique<FrameSlot>();
    slot->depth.resize(intrinsics.width_px, intrinsics.height_px);
    slot->normals.resize(intrinsics.width_px, intrinsics.height_px);
    slot->labels.reserve(std::max(max_columns, pixels / 4));
    slots_.push_back(std::move(slot));
  }
}

std::optional<std::uint16_t> FramePool::claim() {
  for (std::size_t k = 0; k < slots_.size(); ++k) {
    const std::size_t i = (next_ + k) % slots_.size();
    if (!owners_[i].busy.exchange(true, std::memory_order_acquire)) {
      next_ = i + 1;
      return static_cast<std::uint16_t>(i);
    }
  }
  return std::nullopt;
}

void FramePool::release(std::uint16_t index) { owners_[index].busy.store(false, std::memory_order_release); }

std::size_t FramePool::in_flight() const {
  std::size_t n = 0;
  for (std::size_t i = 0; i < slots_.size(); ++i) n += owners_[i].busy.load(std::memory_order_relaxed) ? 1u : 0u;
  return n;
}

}  // namespace travd::daemon
