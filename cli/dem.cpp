// placeholder: replaced by the module that owns `segflux dem`
#include "commands.hpp"
namespace segflux::cli {
void register_dem(CLI::App& app) { app.add_subcommand("dem", "(not yet built)"); }
}  // namespace segflux::cli
