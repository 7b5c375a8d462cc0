// placeholder: replaced by the owner of `segflux bench dem`
#include "commands.hpp"
namespace segflux::cli {
void register_bench_dem(CLI::App& bench) { bench.add_subcommand("dem", "(not yet built)"); }
}  // namespace segflux::cli
