# The `icocal` command line run as a user runs it: a real process on real files.
add_executable(icocal_cli_tests test_design_fit_cli.cpp test_recordings_cli.cpp test_autocal_cli.cpp
  test_gyro_cli.cpp)
target_link_libraries(icocal_cli_tests PRIVATE icocal_core GTest::gtest_main icocal_warnings)
target_compile_definitions(icocal_cli_tests PRIVATE ICOCAL_CLI="$<TARGET_FILE:icocal>"
  ICOCAL_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
add_dependencies(icocal_cli_tests icocal)
gtest_discover_tests(icocal_cli_tests PROPERTIES LABELS cli TIMEOUT 240 DISCOVERY_TIMEOUT 60)
