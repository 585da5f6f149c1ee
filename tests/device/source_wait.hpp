// Waiting on a started source in device tests: for samples, or for a connection status.
#pragma once

#include <chrono>
#include <cstddef>
#include <thread>
#include <vector>

#include "device/source.hpp"

namespace icocal::testing {

/// Reads until `count` samples arrived or `timeout` passed; returns what arrived.
inline std::vector<Sample> readAtLeast(
    ImuSource& source, std::size_t count,
    std::chrono::milliseconds timeout = std::chrono::seconds(5)) {
  std::vector<Sample> all, buffer(256);
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (all.size() < count && std::chrono::steady_clock::now() < deadline) {
    const std::size_t n = source.read(buffer);
    all.insert(all.end(), buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(n));
    if (n == 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return all;
}

/// Waits until the source's status is `status`, for at most `timeout`.
inline bool waitFor(const ImuSource& source, ConnectionStatus status,
                    std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (source.status() != status && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return source.status() == status;
}

}  // namespace icocal::testing
