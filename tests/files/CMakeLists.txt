# The wearable-file readers on real sample files (tests/data, see its README for licences) and
# on damaged copies the tests write.
add_executable(icocal_files_tests
  test_gt3x.cpp
  test_geneactiv.cpp
)
target_link_libraries(icocal_files_tests PRIVATE icocal_core GTest::gtest_main icocal_warnings
                                                 PkgConfig::LIBZIP)
target_compile_definitions(icocal_files_tests PRIVATE ICOCAL_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
gtest_discover_tests(icocal_files_tests PROPERTIES LABELS files TIMEOUT 120 DISCOVERY_TIMEOUT 60)
