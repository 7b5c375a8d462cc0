// segflux — segregation forces in dense sheared granular flows.
// Subcommands register themselves (commands.hpp); errors reach the user as one
// line on stderr and a non-zero exit status.
#include <cstdio>
#include <exception>

#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"segflux: segregation of large grains in dense sheared granular flows "
               "(Guillard, Forterre & Pouliquen, JFM 2016)"};
  app.set_version_flag("--version", std::string("segflux ") + SEGFLUX_VERSION);
  app.require_subcommand(1);
  segflux::cli::register_predict(app);
  segflux::cli::register_force(app);
  segflux::cli::register_dem(app);
  segflux::cli::register_calibrate(app);
  segflux::cli::register_bench(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "segflux: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
