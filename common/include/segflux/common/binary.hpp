#pragma once
// Raw binary records for checkpoints: trivially copyable values and vectors of
// them in native byte order, each vector and string prefixed by its uint64
// length. Read back by the same build on the same machine only (no portability:
// checkpoints carry a magic that changes with their layout). Every reading error
// names the stream (a file, or "the DEM state in FILE").
#include <cstdint>
#include <istream>
#include <limits>
#include <ostream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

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
  [[noreturn]] void fail(const std::string& why) const { throw std::runtime_error(what_ + ": " + why); }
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
  std::string what_;
};

}  // namespace segflux::common
