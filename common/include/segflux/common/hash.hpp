#pragma once
// FNV-1a, 64 bit (Fowler–Noll–Vo): a fast non-cryptographic hash, used for the
// DEM's trajectory checksums and the calibration's run names. Not for security.
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace segflux::common {

inline constexpr std::uint64_t kFnv1aOffsetBasis = 14695981039346656037ull;
inline constexpr std::uint64_t kFnv1aPrime = 1099511628211ull;

class Fnv1a {
 public:
  void bytes(const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t k = 0; k < n; ++k) {
      h_ ^= p[k];
      h_ *= kFnv1aPrime;
    }
  }
  void text(std::string_view s) { bytes(s.data(), s.size()); }
  /// The object representation of each element, in order (native byte order).
  template <class T>
    requires std::is_trivially_copyable_v<T>
  void values(const std::vector<T>& v) {
    if (!v.empty()) bytes(v.data(), v.size() * sizeof(T));
  }
  std::uint64_t value() const { return h_; }
  /// 16 lower-case hex digits.
  std::string hex() const {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h_));
    return buf;
  }

 private:
  std::uint64_t h_ = kFnv1aOffsetBasis;
};

}  // namespace segflux::common
