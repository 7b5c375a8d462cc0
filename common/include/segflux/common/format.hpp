#pragma once
// The number formats of segflux's text, in one place:
//   num(v)         the shortest text that reads back as exactly v ("0.1", not
//                  "0.10000000000000001", "1e+07"): numbers in messages;
//   toml_float(v)  the same digits as TOML writes a float ("800000.0"): echoes of an
//                  input value (common::Section's messages);
//   sig6(v)        six significant digits (printf %.6g): the console lines people read.
// (CSV and TOML outputs keep every digit: their writers use %.17g / toml++.)
// Header-only. laws/, the embeddable floor below common, formats its own messages
// (table coordinates to 12 digits, so a computed node 0.28 + 4 × 0.001 reads 0.284).
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <string>

namespace segflux::common {

inline std::string num(double v) {
  if (std::isnan(v)) return "nan";
  std::array<char, 32> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), r.ptr);
}

/// An input float echoed as TOML writes it ("800000.0", "-0.1", "1e+308"), with the
/// shortest digits that read back exactly (toml++ prints -0.1 as -0.10000000000000001).
inline std::string toml_float(double v) {
  if (std::isnan(v)) return "nan";
  std::array<char, 400> buf{};
  const double a = std::fabs(v);
  const auto fmt = a == 0 || (a >= 1e-4 && a < 1e16) ? std::chars_format::fixed : std::chars_format::scientific;
  std::string t(buf.data(), std::to_chars(buf.data(), buf.data() + buf.size(), v, fmt).ptr);
  if (t.find_first_of(".ei") == std::string::npos) t += ".0";
  return t;
}

inline std::string sig6(double v) {
  if (std::isnan(v)) return "nan";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

}  // namespace segflux::common
