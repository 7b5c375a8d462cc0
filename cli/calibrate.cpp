// placeholder: replaced by the module that owns `segflux calibrate`
#include "commands.hpp"
namespace segflux::cli {
void register_calibrate(CLI::App& app) { app.add_subcommand("calibrate", "(not yet built)"); }
}  // namespace segflux::cli
