# Unit tests of laws/ (rheology, tables, built-in law set, law file) and of the
# local evaluator flux/src/local.cpp.
segflux_add_gtest(test_laws unit
  SOURCES test_rheology.cpp test_table.cpp test_law_set.cpp test_law_file.cpp
  LIBS segflux::laws HDF5::HDF5)
segflux_add_gtest(test_local unit SOURCES test_local.cpp LIBS segflux::flux)
