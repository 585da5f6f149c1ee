// A lock-free single-producer single-consumer ring buffer of samples that, when full, drops
// the oldest sample and counts it (docs/devices.md explains why this is safe).
#pragma once

#include <array>
#include <atomic>
#include <bit>
#include <cassert>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>

#include "core/capture/sample.hpp"

namespace icocal {

/// SPSC ring of Samples. push() from one producer thread, pop() from one consumer thread.
///
/// Drop-oldest without a lock: the consumer owns `tail_` but the producer may advance it by
/// one with a compare-exchange when the ring is full. The consumer copies a batch, then
/// commits it with a compare-exchange on `tail_`; if the producer dropped samples meanwhile
/// the commit fails, the copies (which may have been overwritten) are discarded and the
/// batch is retried. Slots are stored as relaxed atomic words, so a copy that races with a
/// write is a discarded value, never undefined behaviour.
class SampleRing {
 public:
  /// A ring holding at least `capacity` samples (rounded up to a power of two, minimum 2).
  explicit SampleRing(std::size_t capacity)
      : capacity_(std::bit_ceil(capacity < 2 ? std::size_t{2} : capacity)),
        mask_(capacity_ - 1),
        slots_(std::make_unique<Slot[]>(capacity_)) {}

  /// Appends a sample; when full, first drops the oldest one and counts it (producer only).
  void push(const Sample& sample) {
    const std::uint64_t head = head_.load(std::memory_order_relaxed);
    std::uint64_t tail = tail_.load(std::memory_order_acquire);
    if (head - tail >= capacity_) {
      // Full: drop the oldest. If the consumer moved tail meanwhile, there is room now.
      if (tail_.compare_exchange_strong(tail, tail + 1, std::memory_order_acq_rel,
                                        std::memory_order_acquire)) {
        dropped_full_.fetch_add(1, std::memory_order_relaxed);
      }
    }
    store(slots_[head & mask_], sample);
    head_.store(head + 1, std::memory_order_release);
  }

  /// Moves up to out.size() samples, oldest first, into out; returns how many (consumer only).
  std::size_t pop(std::span<Sample> out) {
    for (;;) {
      std::uint64_t tail = tail_.load(std::memory_order_acquire);
      const std::uint64_t head = head_.load(std::memory_order_acquire);
      const std::uint64_t available = head - tail;
      const std::size_t n =
          available < out.size() ? static_cast<std::size_t>(available) : out.size();
      if (n == 0) return 0;
      for (std::size_t i = 0; i < n; ++i) out[i] = load(slots_[(tail + i) & mask_]);
      if (tail_.compare_exchange_strong(tail, tail + n, std::memory_order_acq_rel,
                                        std::memory_order_acquire)) {
        return n;
      }
      // The producer dropped the oldest while we copied: some copies may be torn; retry.
    }
  }

  /// Samples waiting to be read (approximate while the producer runs).
  std::size_t size() const {
    return static_cast<std::size_t>(head_.load(std::memory_order_acquire) -
                                    tail_.load(std::memory_order_acquire));
  }
  /// Capacity in samples (a power of two).
  std::size_t capacity() const { return capacity_; }
  /// Samples dropped because the ring was full.
  std::uint64_t droppedFull() const { return dropped_full_.load(std::memory_order_relaxed); }

 private:
  static constexpr std::size_t kWords = sizeof(Sample) / sizeof(std::uint64_t);
  static_assert(sizeof(Sample) == kWords * sizeof(std::uint64_t), "Sample must be whole words");
  using Words = std::array<std::uint64_t, kWords>;
  struct Slot {
    std::atomic<std::uint64_t> word[kWords];
  };

  static void store(Slot& slot, const Sample& sample) {
    const Words w = std::bit_cast<Words>(sample);
    for (std::size_t i = 0; i < kWords; ++i) slot.word[i].store(w[i], std::memory_order_relaxed);
  }
  static Sample load(const Slot& slot) {
    Words w;
    for (std::size_t i = 0; i < kWords; ++i) w[i] = slot.word[i].load(std::memory_order_relaxed);
    return std::bit_cast<Sample>(w);
  }

  const std::size_t capacity_;
  const std::size_t mask_;
  std::unique_ptr<Slot[]> slots_;
  alignas(64) std::atomic<std::uint64_t> head_{0};
  alignas(64) std::atomic<std::uint64_t> tail_{0};
  alignas(64) std::atomic<std::uint64_t> dropped_full_{0};
};

}  // namespace icocal
