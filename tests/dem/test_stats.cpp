// Unit tests of the statistics (stub; tests follow).
#include <gtest/gtest.h>
#include "segflux/dem/stats.hpp"
