# Unit tests of laws/ (rheology, tables, built-in law set, law file) and of the
# local evaluator flux/src/local.cpp.
segflux_add_gtest(test_laws unit
  SOURCES test_rheology.cpp test_table.cpp test_law_set.cpp test_law_file.cpp
  LIBS segflux::laws HDF5::HDF5)
segflux_add_gtest(test_local unit SOURCES test_local.cpp LIBS segflux::flux)
# The C ABI (flux/capi): one point vs batch vs evaluate_local, errors, threads.
find_package(Threads REQUIRED)
segflux_add_gtest(test_capi unit SOURCES test_capi.cpp LIBS segflux::capi segflux::flux Threads::Threads)
