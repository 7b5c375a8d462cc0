// Slab-averaged profiles (stub; implementation follows).
#include "segflux/dem/profiles.hpp"
