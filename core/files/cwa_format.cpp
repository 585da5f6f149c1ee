#include "core/files/cwa_format.hpp"

#include <cmath>

namespace icocal::cwa {

namespace {

constexpr int kCumulativeDays[12] = {0, 31, 59, 90, 120, 151, 181, 212, 243, 273, 304, 334};

bool isLeap(std::int64_t y) {
  return (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
}
// Leap days in the years 1 … y−1 (y ≥ 1).
std::int64_t leapsBefore(std::int64_t y) {
  --y;
  return y / 4 - y / 100 + y / 400;
}
int daysInMonth(int year, int month) {
  static constexpr int kDays[12] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  return kDays[month - 1] + (month == 2 && isLeap(year) ? 1 : 0);
}

int hexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

std::string urlDecode(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (c == '+') {
      out += ' ';
    } else if (c == '%' && i + 2 < s.size() && hexValue(s[i + 1]) >= 0 && hexValue(s[i + 2]) >= 0) {
      out += char(hexValue(s[i + 1]) * 16 + hexValue(s[i + 2]));
      i += 2;
    } else {
      out += c;  // a lone '%' is kept as it is
    }
  }
  return out;
}

void urlEncode(std::string_view s, std::string& out) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if ((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' ||
        c == '_' || c == '.' || c == '~') {
      out += char(c);
    } else if (c == ' ') {
      out += '+';
    } else {
      out += '%';
      out += kHex[c >> 4];
      out += kHex[c & 15];
    }
  }
}

}  // namespace

std::optional<std::uint8_t> rateCode(double rate_hz, double range_g) {
  int range_bits = -1;
  for (int r = 0; r < 4; ++r)
    if (range_g == double(16 >> r)) range_bits = r;
  if (range_bits < 0) return std::nullopt;
  for (int n = 6; n <= 15; ++n)
    if (rate_hz == 3200.0 / double(1u << (15 - n))) return std::uint8_t((range_bits << 6) | n);
  return std::nullopt;
}

std::uint16_t temperatureRaw(double celsius) {
  const double raw = std::round((celsius + 50.0) * 256.0 / 75.0);
  if (!(raw >= 0)) return 0;  // NaN too
  return std::uint16_t(raw > 1023 ? 1023 : raw);
}

std::int64_t daysFromCivil(int year, int month, int day) {
  return 365 * std::int64_t(year - 1970) + (leapsBefore(year) - leapsBefore(1970)) +
         kCumulativeDays[month - 1] + (month > 2 && isLeap(year) ? 1 : 0) + (day - 1);
}

void civilFromDays(std::int64_t days, int& year, int& month, int& day) {
  // An estimate of the year, then corrected by at most a step or two.
  std::int64_t y = 1970 + (days >= 0 ? days / 365 : (days - 364) / 365);
  while (daysFromCivil(int(y), 1, 1) > days) --y;
  while (daysFromCivil(int(y + 1), 1, 1) <= days) ++y;
  int doy = int(days - daysFromCivil(int(y), 1, 1));
  int m = 1;
  while (m < 12 && doy >= daysInMonth(int(y), m)) doy -= daysInMonth(int(y), m++);
  year = int(y);
  month = m;
  day = doy + 1;
}

std::optional<std::int64_t> unpackTime(std::uint32_t packed) {
  const int year = 2000 + int(packed >> 26);
  const int month = int((packed >> 22) & 0x0F);
  const int day = int((packed >> 17) & 0x1F);
  const int hour = int((packed >> 12) & 0x1F);
  const int minute = int((packed >> 6) & 0x3F);
  const int second = int(packed & 0x3F);
  if (month < 1 || month > 12 || day < 1 || day > daysInMonth(year, month) || hour > 23 ||
      minute > 59 || second > 59)
    return std::nullopt;
  return daysFromCivil(year, month, day) * 86400 + hour * 3600 + minute * 60 + second;
}

std::optional<std::uint32_t> packTime(std::int64_t unix_seconds) {
  const std::int64_t days =
      unix_seconds >= 0 ? unix_seconds / 86400 : (unix_seconds - 86399) / 86400;
  const auto sod = int(unix_seconds - days * 86400);
  int year = 0, month = 0, day = 0;
  civilFromDays(days, year, month, day);
  if (year < 2000 || year > 2063) return std::nullopt;
  return (std::uint32_t(year - 2000) << 26) | (std::uint32_t(month) << 22) |
         (std::uint32_t(day) << 17) | (std::uint32_t(sod / 3600) << 12) |
         (std::uint32_t(sod / 60 % 60) << 6) | std::uint32_t(sod % 60);
}

std::vector<std::pair<std::string, std::string>> decodeAnnotation(std::string_view field) {
  while (!field.empty() && (field.back() == ' ' || field.back() == '\0' ||
                            static_cast<unsigned char>(field.back()) == 0xFF))
    field.remove_suffix(1);
  std::vector<std::pair<std::string, std::string>> pairs;
  while (!field.empty()) {
    const std::size_t amp = field.find('&');
    const std::string_view item = field.substr(0, amp);
    field = amp == std::string_view::npos ? std::string_view{} : field.substr(amp + 1);
    if (item.empty()) continue;
    const std::size_t eq = item.find('=');
    if (eq == std::string_view::npos)
      pairs.emplace_back(urlDecode(item), std::string{});
    else
      pairs.emplace_back(urlDecode(item.substr(0, eq)), urlDecode(item.substr(eq + 1)));
  }
  return pairs;
}

std::string encodeAnnotation(const std::vector<std::pair<std::string, std::string>>& pairs) {
  std::string out;
  for (const auto& [key, value] : pairs) {
    if (!out.empty()) out += '&';
    urlEncode(key, out);
    out += '=';
    urlEncode(value, out);
  }
  return out;
}

}  // namespace icocal::cwa
