# The module graph of ARCHITECTURE.md, enforced (label unit):
#   architecture.modules    the real tree: every include between modules follows
#                           the graph block of ARCHITECTURE.md (check_modules.cmake
#                           prints each violation as file:line: from → to);
#   architecture.fixture    the checker itself: fixture/ breaks the graph in 7
#                           ways and must fail with exactly fixture/expected.txt;
#   architecture.bad_graph  a malformed graph block (not transitive-explicit, a
#                           cycle, a bad line) is rejected before any scan.
# No build needed: each is a `cmake -P` script.
set(_arch ${CMAKE_CURRENT_SOURCE_DIR})
add_test(NAME architecture.modules
  COMMAND ${CMAKE_COMMAND} -DGRAPH=${PROJECT_SOURCE_DIR}/ARCHITECTURE.md -DROOT=${PROJECT_SOURCE_DIR}
          -P ${_arch}/check_modules.cmake)
add_test(NAME architecture.fixture
  COMMAND ${CMAKE_COMMAND} -DCHECKER=${_arch}/check_modules.cmake
          -DGRAPH=${PROJECT_SOURCE_DIR}/ARCHITECTURE.md -DROOT=${_arch}/fixture
          -DEXPECTED=${_arch}/fixture/expected.txt -P ${_arch}/expect_violations.cmake)
add_test(NAME architecture.bad_graph
  COMMAND ${CMAKE_COMMAND} -DCHECKER=${_arch}/check_modules.cmake
          -DGRAPH=${_arch}/bad_graph/ARCHITECTURE.md -DROOT=${_arch}/fixture
          -DEXPECTED=${_arch}/bad_graph/expected.txt -P ${_arch}/expect_violations.cmake)
set_tests_properties(architecture.modules architecture.fixture architecture.bad_graph
  PROPERTIES LABELS unit)
