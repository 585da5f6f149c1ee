# `icocal apply`, `info`, `export` and `report` as processes on real files: apply against the
# core, on a real pty (progress bar) and for memory; the report in headless Chromium.
find_program(ICOCAL_CHROMIUM NAMES chromium chromium-browser)
if(NOT ICOCAL_CHROMIUM)
  message(WARNING "chromium not found: the report test will fail (install it with scripts/setup)")
  set(ICOCAL_CHROMIUM "")
endif()
add_executable(icocal_app_tests test_calibration_cli.cpp test_install.cpp)
target_link_libraries(icocal_app_tests PRIVATE icocal_core GTest::gtest_main icocal_warnings)
target_compile_definitions(icocal_app_tests PRIVATE
  ICOCAL_CLI="$<TARGET_FILE:icocal>"
  ICOCAL_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
  ICOCAL_TEST_CHROMIUM="${ICOCAL_CHROMIUM}"
  ICOCAL_CMAKE="${CMAKE_COMMAND}"
  ICOCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ICOCAL_BINARY_DIR="${PROJECT_BINARY_DIR}")
if(ICOCAL_BUILD_DEVICES)
  target_compile_definitions(icocal_app_tests PRIVATE ICOCAL_WITH_DEVICES=1)
endif()
add_dependencies(icocal_app_tests icocal)
gtest_discover_tests(icocal_app_tests PROPERTIES LABELS app TIMEOUT 180 DISCOVERY_TIMEOUT 60)
