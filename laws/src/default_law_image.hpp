#pragma once
// The bytes of laws/data/default_laws.h5, compiled into the library by CMake
// (laws/CMakeLists.txt embeds the file into a generated source at configure time).
#include <cstddef>

namespace segflux::laws::detail {
extern const unsigned char kDefaultLawImage[];
extern const std::size_t kDefaultLawImageSize;
}  // namespace segflux::laws::detail
