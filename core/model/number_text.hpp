// Numbers as text for files, independent of the C locale: std::to_chars always writes a '.'
// (printf's "%.6f" writes "0,5" once anything has called setlocale(LC_ALL, "") under a
// German or French locale). Each form gives the same bytes as printf in the "C" locale.
#pragma once

#include <charconv>
#include <string>

namespace icocal {

/// Appends v with `decimals` digits after the point, as printf("%.*f") in the C locale.
inline void appendFixed(std::string& out, double v, int decimals) {
  char buf[352];  // the longest double in fixed notation, with its sign and decimals
  out.append(buf, std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, decimals).ptr);
}

/// Appends v with `digits` significant digits, as printf("%.*g") in the C locale.
inline void appendGeneral(std::string& out, double v, int digits) {
  char buf[64];
  out.append(buf, std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, digits).ptr);
}

/// Appends the shortest text that reads back as the same double.
inline void appendShortest(std::string& out, double v) {
  char buf[32];
  out.append(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
}

/// v as printf("%.*f") in the C locale.
inline std::string fixedText(double v, int decimals) {
  std::string s;
  appendFixed(s, v, decimals);
  return s;
}

/// v as printf("%.*g") in the C locale.
inline std::string generalText(double v, int digits) {
  std::string s;
  appendGeneral(s, v, digits);
  return s;
}

}  // namespace icocal
