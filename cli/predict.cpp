// placeholder: replaced by the module that owns `segflux predict`
#include "commands.hpp"
namespace segflux::cli {
void register_predict(CLI::App& app) { app.add_subcommand("predict", "(not yet built)"); }
}  // namespace segflux::cli
