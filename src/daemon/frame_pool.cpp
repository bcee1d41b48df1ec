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

ClaimFlags::ClaimFlags(std::size_t n) : n_(n), flags_(std::make_unique<Flag[]>(n)) {}

std::optional<std::uint16_t> ClaimFlags::claim() {
  for (std::size_t k = 0; k < n_; ++k) {
    const std::size_t i = (next_ + k) % n_;
    if (!flags_[i].busy.exchange(true, std::memory_order_acquire)) {
      next_ = i + 1;
      return static_cast<std::uint16_t>(i);
    }
  }
  return std::nullopt;
}

void ClaimFlags::release(std::uint16_t index) { flags_[index].busy.store(false, std::memory_order_release); }

std::size_t ClaimFlags::taken() const {
  std::size_t n = 0;
  for (std::size_t i = 0; i < n_; ++i) n += flags_[i].busy.load(std::memory_order_relaxed) ? 1u : 0u;
  return n;
}

FramePool::FramePool(std::size_t slots, const Intrinsics& intrinsics, std::size_t max_columns)
    : attached_(slots, kNoBuffer), slot_owners_(slots), normals_owners_(kNormalsBuffers) {
  if (slots == 0 || slots > kMaxSlots) throw std::invalid_argument("FramePool: 1..64 slots");
  slots_.reserve(slots);
  const auto pixels = static_cast<std::size_t>(intrinsics.width_px) * static_cast<std::size_t>(intrinsics.height_px);
  for (std::size_t i = 0; i < slots; ++i) {
    auto slot = std::make_unique<FrameSlot>();
    slot->depth.resize(intrinsics.width_px, intrinsics.height_px);
    slot->labels.reserve(std::max(max_columns, pixels / 4));
    slots_.push_back(std::move(slot));
  }
  normals_.reserve(kNormalsBuffers);
  for (std::size_t i = 0; i < kNormalsBuffers; ++i) {
    normals_.push_back(std::make_unique<NormalImage>());
    normals_.back()->resize(intrinsics.width_px, intrinsics.height_px);
  }
}

std::optional<std::uint16_t> FramePool::claim() { return slot_owners_.claim(); }

void FramePool::release(std::uint16_t index) {
  release_normals(index);
  slot_owners_.release(index);
}

void FramePool::attach_normals(std::uint16_t index, std::uint16_t buffer) {
  release_normals(index);
  attached_[index] = buffer;
}

void FramePool::release_normals(std::uint16_t index) {
  const std::uint16_t buffer = attached_[index];
  if (buffer == kNoBuffer) return;
  attached_[index] = kNoBuffer;
  normals_owners_.release(buffer);
}

}  // namespace travd::daemon
