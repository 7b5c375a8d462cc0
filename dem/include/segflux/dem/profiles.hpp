#pragma once
// Slab-averaged profiles (stub; implementation follows).
#include "segflux/dem/stats.hpp"
namespace segflux::dem {}
