// Fuzz target: the profile CSV reader (scenes::read_profile_csv). It reads a path,
// so each input is written to one file in the fuzzer's temporary directory first.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>

#include "segflux/scenes/profile_csv.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path =
      (std::filesystem::temp_directory_path() / ("segflux_fuzz_profile_" + std::to_string(::getpid()) + ".csv")).string();
  {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    (void)segflux::scenes::read_profile_csv(path);
  } catch (const std::exception&) {
  }
  return 0;
}
