// placeholder: replaced by the module that owns `segflux force`
#include "commands.hpp"
namespace segflux::cli {
void register_force(CLI::App& app) { app.add_subcommand("force", "(not yet built)"); }
}  // namespace segflux::cli
