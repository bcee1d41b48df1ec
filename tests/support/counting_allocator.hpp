// Counts heap allocations of a whole test binary by replacing every form of
// the global allocation functions (so no allocator is ever paired with
// another's free, which sanitizers would report). Include it from exactly one
// translation unit of a test executable; read travd::test::allocation_count().
#pragma once

#include <atomic>
#include <cstdlib>
#include <new>

namespace travd::test {
inline std::atomic<long> g_allocations{0};
inline long allocation_count() { return g_allocations.load(std::memory_order_relaxed); }
// Optional filter: when set, only allocations for which it returns true are
// counted (e.g. those made on the daemon's pipeline threads). It runs inside
// operator new, so it must not allocate.
inline std::atomic<bool (*)()> g_count_if{nullptr};
}  // namespace travd::test

namespace {
using travd::test::g_allocations;

void* counted_alloc(std::size_t size, std::size_t alignment) {
  const auto count_if = travd::test::g_count_if.load(std::memory_order_relaxed);
  if (count_if == nullptr || count_if()) g_allocations.fetch_add(1, std::memory_order_relaxed);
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

