// Unit tests of the slab profiles (stub; tests follow).
#include <gtest/gtest.h>
#include "segflux/dem/profiles.hpp"
