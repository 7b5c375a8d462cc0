#pragma once
// Each subcommand of `segflux` lives in its own file and registers itself here.
#include <CLI/CLI.hpp>

namespace segflux::cli {
void register_predict(CLI::App& app);   // predict.cpp
void register_force(CLI::App& app);     // force.cpp
void register_dem(CLI::App& app);       // dem.cpp
}  // namespace segflux::cli
