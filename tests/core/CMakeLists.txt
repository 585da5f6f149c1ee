add_executable(icocal_core_tests
  test_model.cpp
  test_design.cpp
  test_fit.cpp
  test_recording.cpp
  test_simulator.cpp
)
target_link_libraries(icocal_core_tests PRIVATE icocal_core GTest::gtest_main icocal_warnings)
gtest_discover_tests(icocal_core_tests PROPERTIES LABELS core DISCOVERY_TIMEOUT 60)
