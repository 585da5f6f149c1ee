// A recording read into columns: t (s), x, y, z (g), temperature (°C, NaN unknown), flags, each
// a mapping handed to NumPy without a copy, so the peak is the arrays themselves.
#pragma once

#include <cstdint>
#include <cstdlib>
#include <utility>
#include <functional>
#include <new>
#include <string>

#include "core/files/recording.hpp"
#include "core/files/recording_summary.hpp"

namespace icocal::python {

/// The mapping helpers of Column: a new or grown mapping (nullptr/0 for new; throws
/// std::bad_alloc), its tail beyond `used` bytes unmapped (returns the new length), and unmap.
void* remapBytes(void* old, std::size_t old_bytes, std::size_t new_bytes);
std::size_t trimmedBytes(void* data, std::size_t bytes, std::size_t used);
void unmapBytes(void* data, std::size_t bytes);

/// One growable column in its own anonymous mapping, asked for transparent huge pages: a 7-day
/// file's 2.3 GB of columns are faulted in 2 MB at a time, not 4 kB (page faults were two thirds
/// of the read's time). Grows by mremap (pages move, nothing is copied); untouched capacity is
/// never resident. Owns its mapping until release().
template <class T>
class Column {
 public:
  Column() = default;
  Column(const Column&) = delete;
  Column& operator=(const Column&) = delete;
  ~Column() { unmapBytes(data_, capacity_ * sizeof(T)); }

  /// Room for `n` more values; throws std::bad_alloc when there is no memory.
  T* extend(std::size_t n) {
    if (size_ + n > capacity_) grow(size_ + n);
    T* out = data_ + size_;
    size_ += n;
    return out;
  }
  std::size_t size() const { return size_; }
  T* data() { return data_; }
  /// Gives the mapping (trimmed to the pages in use) to the caller: its start and length in
  /// bytes, to unmapBytes when done. An empty column gives a small mapping all the same.
  std::pair<T*, std::size_t> release() {
    if (!data_) grow(1);
    const std::size_t bytes = trimmedBytes(data_, capacity_ * sizeof(T), size_ * sizeof(T));
    T* out = data_;
    data_ = nullptr;
    size_ = capacity_ = 0;
    return {out, bytes};
  }

 private:
  void grow(std::size_t needed) {
    std::size_t cap = capacity_ ? capacity_ : (std::size_t{4} << 20) / sizeof(T);
    while (cap < needed) cap *= 2;
    data_ = static_cast<T*>(remapBytes(data_, capacity_ * sizeof(T), cap * sizeof(T)));
    capacity_ = cap;
  }
  T* data_ = nullptr;
  std::size_t size_ = 0, capacity_ = 0;
};

struct RecordingColumns {
  Column<double> t, x, y, z;
  Column<float> temperature;
  Column<std::uint32_t> flags;
};

/// Called now and then with the fraction of the file read (0..1); false cancels the read.
using ReadProgress = std::function<bool(double)>;

/// Reads every sample of an open recording into columns, in g (the file's units applied), and
/// summarises it as `inspect` does. Returns the read error, or "cancelled" when progress said so.
Result<RecordingSummary> readColumns(RecordingReader& reader, RecordingColumns& out,
                                     const ReadProgress& progress = {});

}  // namespace icocal::python
