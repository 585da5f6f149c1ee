// The `_icocal=` key of an Axivity device's metadata: encoding, checking, and putting it into
// the metadata without touching the other keys.
#include "core/files/axivity_key.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>

namespace icocal {
namespace {

constexpr std::string_view kVersion = "1";
constexpr std::string_view kModelTag = "sym9";

// CRC-16/CCITT (polynomial 0x1021, initial value 0xFFFF, no reflection).
std::uint16_t crc16(std::string_view text) {
  std::uint16_t crc = 0xFFFF;
  for (const char ch : text) {
    crc ^= static_cast<std::uint16_t>(static_cast<unsigned char>(ch) << 8);
    for (int bit = 0; bit < 8; ++bit) {
      crc = (crc & 0x8000) ? static_cast<std::uint16_t>((crc << 1) ^ 0x1021)
                           : static_cast<std::uint16_t>(crc << 1);
    }
  }
  return crc;
}

void appendNumber(std::string& out, double value) {
  char buffer[32];
  const auto [end, ec] =
      std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::general, 7);
  out.append(buffer, ec == std::errc{} ? end : buffer);
}

std::vector<std::string_view> split(std::string_view text, char separator) {
  std::vector<std::string_view> parts;
  while (true) {
    const std::size_t at = text.find(separator);
    parts.push_back(text.substr(0, at));
    if (at == std::string_view::npos) break;
    text.remove_prefix(at + 1);
  }
  return parts;
}

Result<std::vector<double>> parseNumbers(std::string_view field, char tag, std::size_t count) {
  const std::string name = std::string("field ") + tag;
  if (field.empty() || field[0] != tag) {
    return Error{"the _icocal key has no " + name + " where it should be"};
  }
  const auto parts = split(field.substr(1), '_');
  if (parts.size() != count) {
    return Error{"the _icocal key's " + name + " has " + std::to_string(parts.size()) +
                 " numbers, not " + std::to_string(count)};
  }
  std::vector<double> values;
  for (std::string_view p : parts) {
    double v = NAN;
    const auto [end, ec] = std::from_chars(p.data(), p.data() + p.size(), v);
    if (ec != std::errc{} || end != p.data() + p.size() || !std::isfinite(v)) {
      return Error{"the _icocal key's " + name + " holds '" + std::string(p) +
                   "', which is not a finite number"};
    }
    values.push_back(v);
  }
  return values;
}

int hexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

std::string_view keyOf(std::string_view pair) {
  const std::size_t eq = pair.find('=');
  return pair.substr(0, eq);
}

}  // namespace

std::string encodeIcocalKeyValue(const Calibration& c, std::string_view date) {
  std::string out;
  out += kVersion;
  out += '~';
  out += kModelTag;
  out += '~';
  out += date;
  out += "~S";
  const std::array<double, 6> s{c.S(0, 0), c.S(0, 1), c.S(0, 2), c.S(1, 1), c.S(1, 2), c.S(2, 2)};
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (i) out += '_';
    appendNumber(out, s[i]);
  }
  out += "~O";
  for (int i = 0; i < 3; ++i) {
    if (i) out += '_';
    appendNumber(out, c.O(i));
  }
  char crc[8];
  std::snprintf(crc, sizeof crc, "%04X", crc16(out));
  out += "~C";
  out += crc;
  return out;
}

Result<IcocalKey> decodeIcocalKeyValue(std::string_view value) {
  const std::size_t crc_at = value.rfind("~C");
  if (crc_at == std::string_view::npos || value.size() != crc_at + 6) {
    return Error{
        "the _icocal key has no checksum at its end (~C and 4 hex digits): it was cut "
        "short or edited; send the calibration to the device again"};
  }
  unsigned stored = 0;
  for (std::size_t i = crc_at + 2; i < value.size(); ++i) {
    const int h = hexValue(value[i]);
    if (h < 0) return Error{"the _icocal key's checksum is not 4 hex digits"};
    stored = stored * 16 + static_cast<unsigned>(h);
  }
  const std::string_view body = value.substr(0, crc_at);
  if (crc16(body) != stored) {
    return Error{
        "the _icocal key's checksum does not match its contents: the key was damaged "
        "or edited; send the calibration to the device again"};
  }
  const auto fields = split(body, '~');
  if (fields.empty() || fields[0] != kVersion) {
    return Error{"the _icocal key is of version '" + std::string(fields.empty() ? "" : fields[0]) +
                 "', which this icocal does not read (it reads version 1): update icocal"};
  }
  if (fields.size() != 5) {
    return Error{"the _icocal key has " + std::to_string(fields.size()) +
                 " fields, not 5 (version, model, date, S, O)"};
  }
  if (fields[1] != kModelTag) {
    return Error{"the _icocal key's model '" + std::string(fields[1]) +
                 "' is not one this icocal knows (sym9)"};
  }
  const std::string_view date = fields[2];
  bool digits = date.size() == 8;
  for (const char ch : date) digits = digits && ch >= '0' && ch <= '9';
  if (!digits) return Error{"the _icocal key's date '" + std::string(date) + "' is not YYYYMMDD"};
  auto s = parseNumbers(fields[3], 'S', 6);
  if (!s) return s.error();
  auto o = parseNumbers(fields[4], 'O', 3);
  if (!o) return o.error();
  IcocalKey key;
  key.model = "symmetric-9";
  key.date = std::string(date);
  const std::vector<double>& v = *s;
  key.calibration.S << v[0], v[1], v[2], v[1], v[3], v[4], v[2], v[4], v[5];
  key.calibration.O = Vec3((*o)[0], (*o)[1], (*o)[2]);
  return key;
}

std::string_view trimAxivityMetadata(std::string_view text) {
  while (!text.empty()) {
    const unsigned char last = static_cast<unsigned char>(text.back());
    if (last != ' ' && last != 0 && last != 0xFF) break;
    text.remove_suffix(1);
  }
  return text;
}

std::string urlDecode(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char ch = text[i];
    if (ch == '+') {
      out += ' ';
    } else if (ch == '%' && i + 2 < text.size() && hexValue(text[i + 1]) >= 0 &&
               hexValue(text[i + 2]) >= 0) {
      out += static_cast<char>(hexValue(text[i + 1]) * 16 + hexValue(text[i + 2]));
      i += 2;
    } else {
      out += ch;
    }
  }
  return out;
}

std::vector<std::pair<std::string, std::string>> parseUrlMetadata(std::string_view text) {
  text = trimAxivityMetadata(text);
  if (!text.empty() && text[0] == '?') text.remove_prefix(1);
  std::vector<std::pair<std::string, std::string>> pairs;
  if (text.empty()) return pairs;
  for (std::string_view pair : split(text, '&')) {
    if (pair.empty()) continue;
    const std::size_t eq = pair.find('=');
    pairs.emplace_back(urlDecode(pair.substr(0, eq)), eq == std::string_view::npos
                                                          ? std::string()
                                                          : urlDecode(pair.substr(eq + 1)));
  }
  return pairs;
}

Result<std::string> withIcocalKey(std::string_view metadata, std::string_view value) {
  metadata = trimAxivityMetadata(metadata);
  std::string out;
  if (!metadata.empty() && metadata[0] == '?') {  // a leading '?' belongs to the text
    out += '?';
    metadata.remove_prefix(1);
  }
  bool any = false;
  if (!metadata.empty()) {
    for (std::string_view pair : split(metadata, '&')) {
      if (urlDecode(keyOf(pair)) == kIcocalMetadataKey) continue;  // replaced below
      if (any) out += '&';
      out += pair;
      any = true;
    }
  }
  const std::string key = std::string(kIcocalMetadataKey) + "=" + std::string(value);
  const std::size_t kept = out.size();
  if (any) out += '&';
  out += key;
  if (out.size() > kAxivityMetadataSize) {
    return Error{"the device's metadata already holds " + std::to_string(kept) + " of " +
                 std::to_string(kAxivityMetadataSize) +
                 " characters besides icocal's key, and "
                 "the key needs " +
                 std::to_string(out.size() - kept) + " more (" + std::to_string(out.size()) +
                 " in all): nothing was written. Free " +
                 std::to_string(out.size() - kAxivityMetadataSize) +
                 " characters of it with the software that set it up (e.g. OmGui's metadata "
                 "fields), then send again"};
  }
  return out;
}

Result<IcocalKey> findIcocalKey(const std::vector<std::pair<std::string, std::string>>& metadata) {
  for (const auto& [key, value] : metadata) {
    if (key == kIcocalMetadataKey) return decodeIcocalKeyValue(value);
  }
  return Error{
      "the recording's metadata has no _icocal key: this device was not given a "
      "calibration with `icocal send` before the recording was set up; give --cal FILE"};
}

}  // namespace icocal
