add_executable(icocal_core_tests
  test_model.cpp
  test_design.cpp
  test_fit.cpp
  test_recording.cpp
  test_cwa.cpp
  test_calibration_file.cpp
  test_export.cpp
  test_simulator.cpp
  test_stillness.cpp
  test_session.cpp
  test_verdict.cpp
  test_recording_base.cpp
  test_journal.cpp
  test_rooms.cpp
  test_autocal.cpp
  test_gyro_readers.cpp
  test_gyro_fit.cpp
  test_gyro_cwa.cpp
  test_gyro_block.cpp
)
target_link_libraries(icocal_core_tests PRIVATE icocal_core GTest::gtest_main icocal_warnings)
target_compile_definitions(icocal_core_tests PRIVATE ICOCAL_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
                                                   ICOCAL_TEST_C_COMPILER="${CMAKE_C_COMPILER}"
                                                   ICOCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(icocal_core_tests PROPERTIES LABELS core TIMEOUT 300 DISCOVERY_TIMEOUT 60)
