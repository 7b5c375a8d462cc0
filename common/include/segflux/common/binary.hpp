#pragma once
// Raw binary records for checkpoints: trivially copyable values and vectors of
// them in native byte order, each vector and string prefixed by its uint64
// length. Read back by the same build on the same machine only (no portability:
// checkpoints carry a magic that changes with their layout). Every reading error
// names the stream (a file, or "the DEM state in FILE"): a reader is made once per
// file and handed down to every part's loader, which names its part (`part`), so
// an error reads "dem checkpoint run/checkpoint.bin (the engine state): truncated in …".
//
// A sealed record (write_sealed / read_sealed) is `u64 length | payload | u64
// FNV-1a 64 of the payload`: the reader checks the length against the file's size
// (truncated, trailing bytes) and the hash (any flipped byte) before anything in
// the payload is parsed.
#include <cstdint>
#include <cstring>
#include <iterator>
#include <sstream>
#include <string_view>
#include <istream>
#include <limits>
#include <ostream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "segflux/common/hash.hpp"

namespace segflux::common {

class BinaryWriter {
 public:
  explicit BinaryWriter(std::ostream& o) : o_(o) {}
  template <class T>
    requires std::is_trivially_copyable_v<T>
  BinaryWriter& put(const T& v) {
    o_.write(reinterpret_cast<const char*>(&v), sizeof(T));
    return *this;
  }
  template <class T>
  BinaryWriter& put(const std::vector<T>& v) {
    put(static_cast<std::uint64_t>(v.size()));
    if (!v.empty()) o_.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T)));
    return *this;
  }
  BinaryWriter& put(const std::string& s) {
    put(static_cast<std::uint64_t>(s.size()));
    o_.write(s.data(), static_cast<std::streamsize>(s.size()));
    return *this;
  }
  template <class... T>
  BinaryWriter& all(const T&... v) {
    (put(v), ...);
    return *this;
  }
  bool ok() const { return static_cast<bool>(o_); }

 private:
  std::ostream& o_;
};

class BinaryReader {
 public:
  static constexpr std::size_t any_length = std::numeric_limits<std::size_t>::max();
  /// `what` names the stream in errors ("dem checkpoint run/checkpoint.bin").
  BinaryReader(std::istream& in, std::string what) : in_(in), what_(std::move(what)) {}
  /// Names the part being read in later errors ("" for none).
  void part(std::string p) { part_ = std::move(p); }
  /// Throws std::runtime_error naming the stream (and the part).
  [[noreturn]] void fail(const std::string& why) const {
    throw std::runtime_error(what_ + (part_.empty() ? "" : " (" + part_ + ")") + ": " + why);
  }
  std::istream& stream() { return in_; }
  template <class T>
    requires std::is_trivially_copyable_v<T>
  BinaryReader& get(T& v) {
    in_.read(reinterpret_cast<char*>(&v), sizeof(T));
    check("");
    return *this;
  }
  /// `expect`: the length the vector must have (any_length: whatever was saved).
  template <class T>
  BinaryReader& get(std::vector<T>& v, std::size_t expect = any_length, const char* field = "") {
    const std::uint64_t n = length(sizeof(T), field);
    if (expect != any_length && n != expect)
      fail(std::string("length ") + std::to_string(n) + " of " + field + " where " + std::to_string(expect) +
           " was expected (saved with another layout)");
    v.resize(n);
    if (n) in_.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
    check(field);
    return *this;
  }
  BinaryReader& get(std::string& s) {
    s.resize(length(1, "a string"));
    in_.read(s.data(), static_cast<std::streamsize>(s.size()));
    check("a string");
    return *this;
  }
  template <class... T>
  BinaryReader& all(T&... v) {
    (get(v), ...);
    return *this;
  }

 private:
  std::uint64_t length(std::size_t elem, const char* field) {
    std::uint64_t n = 0;
    get(n);
    // a corrupt length would otherwise try to allocate it (16 GiB is far beyond any state)
    if (n > (std::uint64_t{1} << 34) / elem) fail("corrupt length " + std::to_string(n) + " of " + field);
    return n;
  }
  void check(const std::string& field) const {
    if (!in_) fail(field.empty() ? "truncated" : "truncated in " + field);
  }
  std::istream& in_;
  std::string what_, part_;
};

inline std::uint64_t fnv1a64(std::string_view s) {
  Fnv1a h;
  h.text(s);
  return h.value();
}

/// `payload` as a sealed record (above).
inline void write_sealed(std::ostream& o, std::string_view payload) {
  BinaryWriter w(o);
  w.put(static_cast<std::uint64_t>(payload.size()));
  o.write(payload.data(), static_cast<std::streamsize>(payload.size()));
  w.put(fnv1a64(payload));
}

/// The payload of the sealed record that is the rest of `in` (nothing may follow it).
/// Throws std::runtime_error naming `what` when the rest is shorter than its length
/// says ("truncated or corrupt length": the two cannot be told apart), longer ("trailing bytes"), or its hash differs ("checksum").
inline std::string read_sealed(std::istream& in, const std::string& what) {
  std::string rest((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto fail = [&](const std::string& why) { throw std::runtime_error(what + ": " + why); };
  constexpr std::size_t frame = 2 * sizeof(std::uint64_t);
  if (rest.size() < frame)
    fail("truncated (" + std::to_string(rest.size()) + " bytes after the magic, less than the record's frame)");
  std::uint64_t n = 0, h = 0;
  std::memcpy(&n, rest.data(), sizeof n);
  const std::uint64_t have = rest.size() - frame;
  if (n > have)
    fail("truncated or corrupt length (" + std::to_string(have) + " bytes of payload, its length says " +
         std::to_string(n) + ")");
  if (n < have)
    fail("trailing bytes (" + std::to_string(have - n) + " bytes after the " + std::to_string(n) +
         " that were written): not the file that was written");
  std::memcpy(&h, rest.data() + sizeof n + n, sizeof h);
  std::string payload = rest.substr(sizeof n, n);
  if (fnv1a64(payload) != h) fail("checksum mismatch (FNV-1a 64 of the payload): the file was altered or damaged");
  return payload;
}

}  // namespace segflux::common
