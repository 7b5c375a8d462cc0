// Fuzz target: the law-file reader on an in-memory HDF5 image (laws::read_law_image,
// the path the embedded default law takes), i.e. mutated law files.
#include <cstddef>
#include <cstdint>
#include <exception>

#include "segflux/laws/law_set.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    (void)segflux::laws::read_law_image(data, size, "fuzz.h5");
  } catch (const std::exception&) {
  }
  return 0;
}
