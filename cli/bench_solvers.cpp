// placeholder: replaced by the owner of `segflux bench solvers`
#include "commands.hpp"
namespace segflux::cli {
void register_bench_solvers(CLI::App& bench) { bench.add_subcommand("solvers", "(not yet built)"); }
}  // namespace segflux::cli
