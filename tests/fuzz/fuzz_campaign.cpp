// Fuzz target: the calibration campaign reader (calibrate::parse_campaign), which
// also expands the sweeps into run files.
#include <cstddef>
#include <cstdint>
#include <exception>
#include <string>

#include "segflux/calibrate/campaign.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    (void)segflux::calibrate::parse_campaign(std::string(reinterpret_cast<const char*>(data), size), "fuzz.toml");
  } catch (const std::exception&) {
  }
  return 0;
}
