#pragma once
// Child processes that die with their parent. `segflux calibrate` runs each DEM
// experiment as a child `segflux dem`; killed with SIGKILL it cannot stop them, so
// it hands each child its own pid in kParentPidEnv and the child asks the kernel
// (Linux PR_SET_PDEATHSIG) for SIGTERM when that parent goes away.
namespace segflux::common {

inline constexpr const char* kParentPidEnv = "SEGFLUX_PARENT_PID";

/// If kParentPidEnv is set: arrange for SIGTERM when the parent dies, and exit at
/// once (status 1, one line on stderr) if it has already died. No effect otherwise.
void die_with_parent();

}  // namespace segflux::common
