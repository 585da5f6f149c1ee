// libFuzzer: the device-profile loader on arbitrary text; whatever it accepts must be usable
// by the report parser without going out of bounds.
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "device/profile.hpp"
#include "device/report_parser.hpp"

using namespace icocal;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto profile = parseProfile(text, "fuzz.json");
  if (!profile || profile->transport == Transport::Serial) return 0;
  const ReportLayout& l = profile->report;
  ReportParser parser(l, profile->rate_hz);
  std::vector<std::uint8_t> report(static_cast<std::size_t>(l.length), 0x5a);
  if (l.report_id >= 0) report[0] = static_cast<std::uint8_t>(l.report_id);
  std::vector<Sample> out(parser.maxFrames());
  (void)parser.parse(report, 0.0, out.data());
  return 0;
}
