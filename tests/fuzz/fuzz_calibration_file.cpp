// libFuzzer target for the calibration-file reader. Two modes, by the first byte:
//   even: the input is the whole file text;
//   odd:  the input edits the golden file (offset, bytes to delete, bytes to insert), which
//         reaches the field checks deep inside a valid document.
// Invariants: never a crash or sanitizer report; whatever is accepted is rewritten and read
// back to the same text (the writer and the reader agree).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "core/files/calibration_file.hpp"

namespace {

std::string golden;

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  std::ifstream in(ICOCAL_GOLDEN_PATH, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  golden = s.str();
  if (golden.empty()) {
    std::fprintf(stderr, "cannot read %s\n", ICOCAL_GOLDEN_PATH);
    std::abort();
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  std::string text;
  if ((data[0] & 1) == 0 || size < 4) {
    text.assign(reinterpret_cast<const char*>(data + 1), size - 1);
  } else {
    text = golden;
    const std::size_t at = (std::size_t(data[1]) << 8 | data[2]) % text.size();
    const std::size_t erase = std::min<std::size_t>(data[3] % 16, text.size() - at);
    text.replace(at, erase, reinterpret_cast<const char*>(data + 4), size - 4);
  }
  auto first = icocal::parseCalibrationFile(text, "fuzz");
  if (!first.ok()) {
    if (first.error().message.empty()) std::abort();  // every refusal says why
    return 0;
  }
  const std::string written = icocal::formatCalibrationFile(*first);
  auto second = icocal::parseCalibrationFile(written, "rewritten");
  if (!second.ok()) {
    std::fprintf(stderr, "accepted, but its rewrite is refused: %s\n",
                 second.error().message.c_str());
    std::abort();
  }
  if (icocal::formatCalibrationFile(*second) != written) std::abort();
  return 0;
}
