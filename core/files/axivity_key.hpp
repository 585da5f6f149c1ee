// The calibration carried in an Axivity AX3/AX6's own metadata: one compact `_icocal=` key in
// the 448 URL-encoded characters (`key=value&…`) that the device keeps and writes into the
// header of its next recording (.cwa "annotation"). `icocal send` adds it to the device, the
// .cwa reader finds it in RecordingInfo::metadata, and `--cal auto` uses it. Every other key
// of the metadata is kept byte for byte. Format and checks: docs/devices.md, "Axivity".
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/model/model.hpp"
#include "core/model/result.hpp"

namespace icocal {

/// The name of the key icocal adds to a device's metadata.
inline constexpr std::string_view kIcocalMetadataKey = "_icocal";
/// Characters of metadata an AX3/AX6 keeps (14 chunks of 32).
inline constexpr std::size_t kAxivityMetadataSize = 448;

/// What the key says.
struct IcocalKey {
  Calibration calibration;  ///< A = S (V + O), S symmetric, V and O in g
  std::string model;        ///< "symmetric-9" (the only model version 1 carries)
  std::string date;         ///< the calibration's date, YYYYMMDD (UTC)
};

/// The key's value: `1~sym9~YYYYMMDD~S<6 numbers>~O<3 numbers>~C<crc>`, numbers separated by
/// `_` (S's upper triangle row by row: S11 S12 S13 S22 S23 S33; O in g), 7 significant
/// digits, and a CRC-16/CCITT of everything before `~C` in 4 hex digits. Only unreserved URL
/// characters, so the value is its own URL encoding. `date` must be 8 digits.
std::string encodeIcocalKeyValue(const Calibration& calibration, std::string_view date);
/// Reads a value made by encodeIcocalKeyValue (already URL-decoded): refuses a wrong
/// version, a missing field, a number that does not parse or is not finite, and a checksum
/// that does not match, saying which.
Result<IcocalKey> decodeIcocalKeyValue(std::string_view value);

/// Metadata text as the device holds it, trailing spaces, NULs and 0xFF removed.
std::string_view trimAxivityMetadata(std::string_view text);
/// URL decoding (`%HH`, `+` as a space); malformed escapes are kept as they are.
std::string urlDecode(std::string_view text);
/// The `key=value&…` pairs of metadata text, URL-decoded, in order (a leading `?` ignored).
std::vector<std::pair<std::string, std::string>> parseUrlMetadata(std::string_view text);

/// `metadata` (trimmed) with `_icocal=VALUE` in place of any `_icocal` pair it held, or
/// appended after a `&`: every other byte is kept as it was, in the same order. Refused,
/// saying how many characters are used and needed, when the result would not fit in 448.
Result<std::string> withIcocalKey(std::string_view metadata, std::string_view value);

/// The `_icocal` key among metadata pairs (e.g. RecordingInfo::metadata): its decoded value,
/// or an error saying that there is none or what is wrong with it.
Result<IcocalKey> findIcocalKey(const std::vector<std::pair<std::string, std::string>>& metadata);

}  // namespace icocal
