// `segflux bench <what>`: error against run time for each part of segflux.
#include "commands.hpp"

namespace segflux::cli {
void register_bench(CLI::App& app) {
  auto* bench = app.add_subcommand("bench", "Measure error against run time (work–precision)");
  bench->require_subcommand(1);
  register_bench_solvers(*bench);
  register_bench_dem(*bench);
}
}  // namespace segflux::cli
