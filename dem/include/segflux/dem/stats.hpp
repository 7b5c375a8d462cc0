#pragma once
// Statistics of correlated time series (stub; implementation follows).
#include <span>
namespace segflux::dem {}
