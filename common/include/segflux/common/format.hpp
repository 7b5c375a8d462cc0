#pragma once
// The number formats of segflux's text, in one place:
//   num(v)         the shortest text that reads back as exactly v ("0.1", not
//                  "0.10000000000000001", "1e+07"): numbers in messages;
//   toml_float(v)  the same digits as TOML writes a float ("800000.0"): echoes of an
//                  input value (common::Section's messages);
//   sig6(v)        six significant digits (printf %.6g): the console lines people read;
//   visible(text)  any text echoed from an input into a message: control bytes, DEL and
//                  bytes that are not valid UTF-8 as \xNN, U+FEFF/U+200B as \u{FEFF}, at
//                  most 60 characters then "…" (a binary file's first line stays short);
//                  visible_path(p) the same, uncut, for file names.
// (CSV and TOML outputs keep every digit: their writers use %.17g / toml++.)
// Header-only. laws/, the embeddable floor below common, formats its own messages
// (table coordinates to 12 digits, so a computed node 0.28 + 4 × 0.001 reads 0.284).
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <string>
#include <string_view>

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

/// Input text made visible and bounded for a message (see the file comment). Valid
/// UTF-8 letters (é, γ̇) are kept; a NUL no longer cuts the message short.
inline std::string visible(std::string_view text, std::size_t max_chars = 60) {
  std::string out;
  std::size_t chars = 0;
  auto hex = [&](unsigned char c) {
    static const char* digits = "0123456789ABCDEF";
    out += "\\x";
    out += digits[c >> 4];
    out += digits[c & 15];
  };
  for (std::size_t i = 0; i < text.size();) {
    if (chars == max_chars) return out + "\u2026";
    const auto c = static_cast<unsigned char>(text[i]);
    ++chars;
    if (c >= 0x20 && c < 0x7F) {
      out += static_cast<char>(c);
      ++i;
      continue;
    }
    // the length of a well-formed UTF-8 sequence starting here, 0 if none
    std::size_t n = c >= 0xC2 && c <= 0xDF ? 2 : c >= 0xE0 && c <= 0xEF ? 3 : c >= 0xF0 && c <= 0xF4 ? 4 : 0;
    if (n && i + n <= text.size()) {
      for (std::size_t k = 1; k < n; ++k)
        if ((static_cast<unsigned char>(text[i + k]) & 0xC0) != 0x80) n = 0;
    } else {
      n = 0;
    }
    if (n == 2 && c == 0xC2 && static_cast<unsigned char>(text[i + 1]) < 0xA0) n = 0;  // C1 controls
    if (n) {
      const std::string_view seq = text.substr(i, n);
      if (seq == "\xEF\xBB\xBF")
        out += "\\u{FEFF}";
      else if (seq == "\xE2\x80\x8B")
        out += "\\u{200B}";
      else
        out += seq;
      i += n;
    } else {
      hex(c);
      ++i;
    }
  }
  return out;
}

/// A path echoed from an input: made visible like any text, but not cut (4096 is
/// PATH_MAX), since the message must let one find the file.
inline std::string visible_path(std::string_view path) { return visible(path, 4096); }

inline std::string sig6(double v) {
  if (std::isnan(v)) return "nan";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

}  // namespace segflux::common
