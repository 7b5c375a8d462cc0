// Fuzz target: the DEM experiment reader (dem::parse_experiment).
#include <cstddef>
#include <cstdint>
#include <exception>
#include <string>

#include "segflux/dem/experiment.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    (void)segflux::dem::parse_experiment(std::string(reinterpret_cast<const char*>(data), size), "fuzz.toml");
  } catch (const std::exception&) {
  }
  return 0;
}
