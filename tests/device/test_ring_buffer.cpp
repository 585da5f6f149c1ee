#include "device/ring_buffer.hpp"

#include <gtest/gtest.h>

#include <thread>
#include <vector>

namespace icocal {
namespace {

Sample numbered(std::uint64_t i) {
  Sample s;
  s.t = static_cast<double>(i);
  s.axes = {static_cast<double>(i), -static_cast<double>(i), static_cast<double>(i) * 0.5};
  s.flags = static_cast<std::uint32_t>(i & 0xff);
  return s;
}

TEST(SampleRing, RoundsCapacityUpToAPowerOfTwo) {
  EXPECT_EQ(SampleRing(5).capacity(), 8u);
  EXPECT_EQ(SampleRing(0).capacity(), 2u);
  EXPECT_EQ(SampleRing(1024).capacity(), 1024u);
}

TEST(SampleRing, PopsInOrderAndPartially) {
  SampleRing ring(8);
  for (int i = 0; i < 5; ++i) ring.push(numbered(i));
  std::vector<Sample> out(3);
  ASSERT_EQ(ring.pop(out), 3u);
  EXPECT_EQ(out[0].t, 0.0);
  EXPECT_EQ(out[2].t, 2.0);
  ASSERT_EQ(ring.pop(out), 2u);
  EXPECT_EQ(out[1].t, 4.0);
  EXPECT_EQ(ring.pop(out), 0u);
  EXPECT_EQ(ring.droppedFull(), 0u);
}

TEST(SampleRing, FullRingDropsTheOldestAndCountsThem) {
  SampleRing ring(4);
  for (int i = 0; i < 10; ++i) ring.push(numbered(i));
  EXPECT_EQ(ring.droppedFull(), 6u);
  std::vector<Sample> out(16);
  ASSERT_EQ(ring.pop(out), 4u);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(out[i].t, 6.0 + i) << i;
}

TEST(SampleRing, KeepsNanTemperatureAndFlags) {
  SampleRing ring(2);
  Sample s = numbered(3);
  s.flags = kSampleSaturated | kSampleSequenceGap;
  ring.push(s);
  Sample out[1];
  ASSERT_EQ(ring.pop(out), 1u);
  EXPECT_FALSE(out[0].hasTemperature());
  EXPECT_TRUE(out[0].saturated());
  EXPECT_TRUE(out[0].afterGap());
}

// A fast producer against a slow, bursty consumer on a small ring: every sample the consumer
// sees is whole (not torn), in order, and received + dropped accounts for all pushed.
TEST(SampleRing, ConcurrentProducerConsumerLosesNothingUncounted) {
  SampleRing ring(64);
  constexpr std::uint64_t kCount = 400000;
  std::thread producer([&] {
    for (std::uint64_t i = 0; i < kCount; ++i) ring.push(numbered(i));
  });
  std::vector<Sample> out(48);
  std::uint64_t received = 0;
  double last = -1.0;
  while (last != static_cast<double>(kCount - 1)) {
    const std::size_t n = ring.pop(out);
    for (std::size_t k = 0; k < n; ++k) {
      const Sample& s = out[k];
      ASSERT_GT(s.t, last);
      ASSERT_EQ(s.axes[0], s.t);
      ASSERT_EQ(s.axes[1], -s.t);
      ASSERT_EQ(s.axes[2], s.t * 0.5);
      ASSERT_EQ(s.flags, static_cast<std::uint32_t>(static_cast<std::uint64_t>(s.t) & 0xff));
      last = s.t;
    }
    received += n;
    if ((received & 7) == 0) std::this_thread::yield();
  }
  producer.join();
  EXPECT_EQ(ring.pop(out), 0u);  // the newest sample is never dropped, so none is left
  EXPECT_EQ(received + ring.droppedFull(), kCount);
  EXPECT_EQ(last, static_cast<double>(kCount - 1));
}

}  // namespace
}  // namespace icocal
