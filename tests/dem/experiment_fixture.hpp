#pragma once
// The small experiment and the scratch directories of the experiment driver's tests
// (test_experiment.cpp, test_checkpoint.cpp).
#include <filesystem>
#include <string>

#include "segflux/dem/experiment.hpp"

namespace dem_test {
inline const char* kSmall = R"(experiment = "segregation"
seed = 5
[cell]
width_d = 9
particles = 70
P0 = 1600
V = 1.0
gravity = [1.0, -3.0]
[intruder]
diameter_d = 2
z0 = 0.5
[run]
steady_window = 0.2
steady_min = 0.4
steady_max = 0.6
measure_strain = 0.4
sample_strain = 0.02
[measure]
fit_half_width_d = 3
wall_skip_d = 1
)";

inline std::filesystem::path fresh(const std::string& name) {
  std::filesystem::path p = std::filesystem::path(SEGFLUX_BINARY_DIR) / "tests" / "dem" / name;
  std::filesystem::remove_all(p);
  return p;
}

// A quiet run in a fresh directory that stops (as if killed) at its first checkpoint.
inline segflux::dem::RunOptions stop_at_first_checkpoint(const std::string& name, double every) {
  segflux::dem::RunOptions o;
  o.out_dir = fresh(name);
  o.progress = false;
  o.checkpoint_every = every;
  o.stop_after_steps = 1;
  return o;
}
}  // namespace dem_test
