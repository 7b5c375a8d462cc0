#include "segflux/common/process.hpp"

#include <sys/prctl.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace segflux::common {

void die_with_parent() {
  const char* v = std::getenv(kParentPidEnv);
  if (!v || !*v) return;
  ::prctl(PR_SET_PDEATHSIG, SIGTERM);
  // the parent may have died between the spawn and the prctl: then we were re-parented
  if (std::to_string(::getppid()) != v) {
    std::fprintf(stderr, "segflux: error: the parent process %s (%s) is gone; not starting\n", v, kParentPidEnv);
    std::exit(1);
  }
}

}  // namespace segflux::common
