# segflux calibrate: fits (unit), campaign parsing (unit), runner and the fit
# chain against a fake `segflux dem` with known laws (unit), and the CLI end to
# end on the fake (validation of the wiring, not of physics).
add_executable(fake_dem fake_dem.cpp)
target_link_libraries(fake_dem PRIVATE tomlplusplus::tomlplusplus)

segflux_add_gtest(test_calibrate_fits unit SOURCES test_fits.cpp LIBS segflux::calibrate)
segflux_add_gtest(test_calibrate_campaign unit SOURCES test_campaign.cpp LIBS segflux::calibrate)
segflux_add_gtest(test_calibrate_runner unit SOURCES test_runner.cpp LIBS segflux::calibrate)
target_compile_definitions(test_calibrate_runner PRIVATE FAKE_DEM="$<TARGET_FILE:fake_dem>")
add_dependencies(test_calibrate_runner fake_dem)
