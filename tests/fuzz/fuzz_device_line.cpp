// libFuzzer: serial line splitting and parsing (MotionCal Raw:, x,y,z, t,x,y,z) on arbitrary
// bytes fed in arbitrary chunks.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "device/line_parser.hpp"

using namespace icocal;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const auto format = static_cast<LineFormat>(data[0] % 4);
  LineSplitter split;
  std::string line;
  bool overlong = false;
  std::size_t at = 1;
  while (at < size) {
    const std::size_t chunk = std::min<std::size_t>(size - at, 1 + data[at] % 97);
    split.feed(std::string_view(reinterpret_cast<const char*>(data + at), chunk));
    at += chunk;
    while (split.next(line, overlong)) {
      if (line.size() > LineSplitter::kMaxLine) __builtin_trap();
      if (line.find('\n') != std::string::npos) __builtin_trap();
      LineOutcome o = parseLine(line, format, 0.001);
      if (o.kind == LineKind::Sample && !o.sample.finite()) __builtin_trap();
    }
  }
  // The whole input as one line, too.
  LineOutcome o = parseLine(std::string_view(reinterpret_cast<const char*>(data), size), format);
  if (o.kind == LineKind::Sample && !o.sample.finite()) __builtin_trap();
  return 0;
}
