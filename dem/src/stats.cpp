// Statistics of correlated time series (stub; implementation follows).
#include "segflux/dem/stats.hpp"
