#include <catch2/catch.hpp>

#include <array>
#include <atomic>
#include <cstdint>
#include <thread>

#include "core/triple_buffer.hpp"

using travd::TripleBuffer;

TEST_CASE("triple buffer hands over the newest published value", "[core][triple_buffer]") {
  TripleBuffer<int> buffer(7);
  CHECK(buffer.latest() == 7);  // nothing published yet: the initial value
  buffer.back() = 1;
  buffer.publish();
  buffer.back() = 2;
  buffer.publish();
  CHECK(buffer.latest() == 2);  // 1 was overwritten before anyone looked
  CHECK(buffer.latest() == 2);  // stays until something newer comes
  buffer.back() = 3;
  CHECK(buffer.latest() == 2);  // filled but not published: invisible
  buffer.publish();
  CHECK(buffer.latest() == 3);
}

TEST_CASE("triple buffer: the consumer never sees a torn or older value", "[core][triple_buffer]") {
  // Each value is an array whose words must all agree; sequence numbers must
  // never go back. Run under TSan in CI, which also checks the hand-over.
  struct Value {
    std::array<std::uint64_t, 16> words{};
  };
  TripleBuffer<Value> buffer;
  constexpr std::uint64_t kPublishes = 200000;
  std::atomic<bool> done{false};
  std::thread producer([&] {
    for (std::uint64_t n = 1; n <= kPublishes; ++n) {
      buffer.back().words.fill(n);
      buffer.publish();
    }
    done.store(true);
  });
  std::uint64_t last = 0, torn = 0, backwards = 0, reads = 0;
  while (!done.load() || last < kPublishes) {
    const Value& v = buffer.latest();
    for (const std::uint64_t w : v.words) torn += w != v.words[0] ? 1u : 0u;
    backwards += v.words[0] < last ? 1u : 0u;
    last = std::max(last, v.words[0]);
    ++reads;
  }
  producer.join();
  CHECK(torn == 0);
  CHECK(backwards == 0);
  CHECK(last == kPublishes);
  CHECK(reads > 0);
}
