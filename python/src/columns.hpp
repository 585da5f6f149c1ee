// A recording read into columns: t (s), x, y, z (g), temperature (°C, NaN unknown), flags, each
// a malloc'd buffer handed to NumPy without a copy. Growth by realloc, which for buffers of this
// size moves pages (mremap) rather than copying them, so the peak is the arrays themselves.
#pragma once

#include <cstdint>
#include <cstdlib>
#include <functional>
#include <new>
#include <string>

#include "core/files/recording.hpp"
#include "core/files/recording_summary.hpp"

namespace icocal::python {

/// One growable column. Owns its buffer until release().
template <class T>
class Column {
 public:
  Column() = default;
  Column(const Column&) = delete;
  Column& operator=(const Column&) = delete;
  ~Column() { std::free(data_); }

  /// Room for `n` more values; throws std::bad_alloc when there is no memory.
  T* extend(std::size_t n) {
    if (size_ + n > capacity_) {
      std::size_t cap = capacity_ ? capacity_ : std::size_t{1} << 16;
      while (cap < size_ + n) cap *= 2;
      void* p = std::realloc(data_, cap * sizeof(T));
      if (!p) throw std::bad_alloc();
      data_ = static_cast<T*>(p);
      capacity_ = cap;
    }
    T* out = data_ + size_;
    size_ += n;
    return out;
  }
  std::size_t size() const { return size_; }
  T* data() { return data_; }
  /// Gives the buffer (trimmed to size) to the caller, who frees it with std::free.
  T* release() {
    if (size_ && size_ < capacity_)
      if (void* p = std::realloc(data_, size_ * sizeof(T))) data_ = static_cast<T*>(p);
    T* out = data_;
    data_ = nullptr;
    size_ = capacity_ = 0;
    return out;
  }

 private:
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
