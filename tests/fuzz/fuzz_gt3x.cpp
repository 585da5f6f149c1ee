// libFuzzer target for Gt3xReader: arbitrary bytes as a .gt3x (ZIP) archive, read from memory.
// Seeded with tests/data, whose ggir_actigraph_testfile.gt3x stores log.bin uncompressed, so
// mutations reach the record parser (libzip's CRC then fails at the end, which is reported).
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "core/files/gt3x_reader.hpp"
#include "wearable_checks.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  auto reader = icocal::Gt3xReader::openMemory({data, size});
  if (!reader.ok()) {
    if (reader.error().message.empty()) std::abort();
    return 0;
  }
  icocal::fuzz::drain(**reader);
  if ((*reader)->accelScale() <= 0) std::abort();
  return 0;
}
