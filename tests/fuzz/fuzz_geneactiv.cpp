// libFuzzer target for GeneActivReader: arbitrary bytes as a GENEActiv .bin file, read from
// memory. Seeded with tests/data (the two GENEActiv sample files).
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "core/files/geneactiv_reader.hpp"
#include "wearable_checks.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  auto reader = icocal::GeneActivReader::openMemory({data, size});
  if (!reader.ok()) {
    if (reader.error().message.empty()) std::abort();
    return 0;
  }
  icocal::fuzz::drain(**reader);
  for (int g : (*reader)->gains())
    if (g == 0) std::abort();
  return 0;
}
