// Device profiles: JSON files (assets/profiles/*.json) that say how to find a μ-IMU, start and
// stop it, and turn its input reports or lines into Samples. Format: docs/device-protocol.md.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/model/model.hpp"
#include "core/model/result.hpp"
#include "device/source.hpp"

namespace icocal {

/// Integer encodings of a report field.
enum class FieldType { Int8, UInt8, Int16, UInt16, Int32, UInt32 };

/// Where an integer sits in a report, and how it is encoded.
struct ReportField {
  int offset = -1;  ///< byte offset; -1: the report has no such field
  FieldType type = FieldType::Int16;
  bool big_endian = false;

  bool present() const { return offset >= 0; }
  /// Size in bytes of the encoding.
  int size() const;
};

/// Layout of a binary input report (HID input report or USB bulk/interrupt packet).
struct ReportLayout {
  int report_id = -1;                  ///< expected first byte; -1: the report has no id byte
  int length = 64;                     ///< bytes per report, including the id byte
  ReportField sequence;                ///< wrapping sequence counter (optional)
  bool sequence_counts_frames = true;  ///< counter advances by frames (else by reports)
  ReportField frame_count;          ///< number of frames in this report (optional; else max_frames)
  int frames_offset = 0;            ///< byte offset of the first frame
  int frame_stride = 6;             ///< bytes per frame
  int max_frames = 1;               ///< frames that fit in a report
  std::array<ReportField, 3> axes;  ///< raw axis fields, offsets relative to the frame
  std::array<int, 3> axis_order{0, 1, 2};  ///< x, y, z come from raw axis axis_order[i]
  std::array<int, 3> axis_sign{1, 1, 1};   ///< and are multiplied by axis_sign[i]
  ReportField temperature;                 ///< per report (optional)
  double temperature_scale = 1.0;          ///< °C per unit
  double temperature_offset = 0.0;         ///< °C at raw 0
  bool has_temperature_invalid = false;
  std::int64_t temperature_invalid = 0;  ///< raw value meaning "no reading"
};

/// Text line formats of serial devices.
enum class LineFormat {
  Auto,  ///< decided per line: `Raw:` prefix, else 3, 4 or 5 numbers
  Raw,   ///< MotionCal/Adafruit `Raw:ax,ay,az,gx,gy,gz,mx,my,mz` (accel = first three)
  Xyz,   ///< `x,y,z`
  Txyz,  ///< `t,x,y,z[,temp]`
};

/// A command sent to start or stop streaming.
struct DeviceCommand {
  enum class Kind { HidOutput, HidFeature, UsbControl, UsbBulkOut, SerialText };
  Kind kind = Kind::HidOutput;
  std::vector<std::uint8_t> bytes;   ///< report (id first) / control data / bulk data / text
  std::uint8_t request_type = 0x40;  ///< USB control: bmRequestType
  std::uint8_t request = 0;          ///< USB control: bRequest
  std::uint16_t value = 0;           ///< USB control: wValue
  std::uint16_t index = 0;           ///< USB control: wIndex
  std::uint8_t endpoint = 0x02;      ///< USB bulk OUT endpoint
  int delay_ms = 0;                  ///< wait after sending
};

/// Everything icocal knows about a device model.
struct DeviceProfile {
  std::string name;         ///< unique id, e.g. "icocal-mu-imu-hid"
  std::string description;  ///< human-readable device name
  std::string file;         ///< where it was loaded from
  Transport transport = Transport::Hid;
  std::uint16_t vid = 0;  ///< 0 matches any (serial profiles)
  std::uint16_t pid = 0;
  // USB
  int interface_number = 0;
  std::uint8_t in_endpoint = 0x81;
  bool interrupt = false;  ///< interrupt IN (else bulk IN)
  // Serial
  LineFormat line_format = LineFormat::Auto;
  int baud = 115200;
  double time_scale = 1.0;  ///< serial `t` column: seconds per unit (0.001 for millis())
  // Reports (hid, usb)
  ReportLayout report;
  // Units
  std::string units = "counts";
  double sensitivity = 256.0;  ///< units per g
  Vec3 zero = Vec3::Zero();
  double range_g = 2.0;
  double rate_hz = 100.0;
  /// Noise density of the accelerometer (g/√Hz; profile field `noise_ug_per_sqrt_hz` in
  /// µg/√Hz), 0 when unknown, and its bandwidth (Hz; `bandwidth_hz`, default rate_hz / 2).
  double noise_density_g = 0.0;
  double bandwidth_hz = 0.0;
  /// Per-pose model error of the part (g, profile field `pose_error_mg` in mg): how far a
  /// still pose misses |A| = 1 beyond its noise (nonlinearity, hysteresis). Default 2 mg
  /// (kDefaultPoseModelErrorG, a MEMS part); the verdict's outlier test and weights use it.
  double pose_error_g = 0.002;
  std::vector<DeviceCommand> start;
  std::vector<DeviceCommand> stop;

  /// The nominal input units of the profile.
  InputUnits inputUnits() const;
  /// White noise per axis at rate_hz (g rms): density × √bandwidth; 0 when unknown.
  double noiseG() const;
  /// Fills what the profile says of a device: profile name, units, input units, rate, noise,
  /// per-pose model error.
  void describe(DeviceInfo& info) const;
};

/// Parses and validates a profile. Errors name the file and the field: "profile
/// 'x.json': field `report.axes[1].offset` must be an integer in 0..63".
Result<DeviceProfile> parseProfile(std::string_view json_text, const std::string& file_name);

/// The largest profile file read (a profile is a few kB).
inline constexpr std::size_t kMaxProfileBytes = std::size_t{1} << 20;

/// Reads and parses a profile file; refuses one over kMaxProfileBytes without reading it all.
Result<DeviceProfile> loadProfile(const std::string& path);

/// All profiles of a directory, and the files that were refused (with why).
struct ProfileSet {
  std::vector<DeviceProfile> profiles;
  std::vector<Error> problems;

  /// The profile for a transport and VID/PID, or nullptr. Exact VID/PID before wildcards.
  const DeviceProfile* find(Transport transport, std::uint16_t vid, std::uint16_t pid) const;
  /// The profile of that name (or whose file name is that), or nullptr.
  const DeviceProfile* byName(std::string_view name) const;
};

/// Loads every *.json in dir (sorted by name). A missing dir gives an empty set with a problem.
ProfileSet loadProfiles(const std::string& dir);

/// The profile directory to use: options.profile_dir, else $ICOCAL_PROFILE_DIR, else the
/// built-in assets/profiles of the source tree.
std::string profileDirectory(const SourceOptions& options);

/// Resolves the profile for a device: options.profile (a name in the directory or a file
/// path) if given, else a match on transport and VID/PID. The error says where it looked.
Result<DeviceProfile> resolveProfile(const SourceOptions& options, Transport transport,
                                     std::uint16_t vid, std::uint16_t pid);

}  // namespace icocal
