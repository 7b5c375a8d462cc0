# flux: the local evaluator (flux/src/local.cpp) and the C ABI over it (flux/capi).
segflux_add_gtest(test_local unit SOURCES test_local.cpp LIBS segflux::flux)
# The C ABI (flux/capi): one point vs batch vs evaluate_local, errors, threads.
find_package(Threads REQUIRED)
segflux_add_gtest(test_capi unit SOURCES test_capi.cpp LIBS segflux::capi segflux::flux Threads::Threads)
# libsegflux.so needs only the local law: its NEEDED entries (readelf -d on the
# built file, the one `cmake --install` copies) name no SUNDIALS library.
find_program(SEGFLUX_READELF NAMES readelf ${CMAKE_READELF})
if(SEGFLUX_READELF)
  add_test(NAME capi.no_sundials_needed
    COMMAND ${CMAKE_COMMAND} -DREADELF=${SEGFLUX_READELF} -DLIB=$<TARGET_FILE:segflux_capi>
            -P ${CMAKE_CURRENT_SOURCE_DIR}/check_needed.cmake)
  set_tests_properties(capi.no_sundials_needed PROPERTIES LABELS unit)
endif()
