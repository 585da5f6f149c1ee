# icocal_device_tests: one gtest executable. Plain tests run directly; the HID/USB ones run
# under umockdev (umockdev-run replays recorded devices, umockdev-wrapper for a testbed).
add_executable(icocal_device_tests
  test_ring_buffer.cpp
  test_sim_source.cpp
  test_replay_record.cpp
  test_profile.cpp
  test_parsers.cpp
  test_serial_pty.cpp
  test_umockdev_hid.cpp
  test_umockdev_usb.cpp
)
pkg_check_modules(UMOCKDEV REQUIRED IMPORTED_TARGET umockdev-1.0)
find_program(UMOCKDEV_WRAPPER umockdev-wrapper REQUIRED)
target_link_libraries(icocal_device_tests PRIVATE icocal_device GTest::gtest_main icocal_warnings util
                      PkgConfig::UMOCKDEV)
target_compile_definitions(icocal_device_tests
  PRIVATE ICOCAL_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
          ICOCAL_PROFILE_DIR_FOR_TESTS="${PROJECT_SOURCE_DIR}/assets/profiles")
gtest_discover_tests(icocal_device_tests
  TEST_FILTER "-Umockdev*"
  PROPERTIES LABELS device TIMEOUT 60
  DISCOVERY_TIMEOUT 60)

# Device emulation: the testbed lives in the test process, preloaded by umockdev-wrapper.
foreach(suite UmockdevHid UmockdevUsb)
  add_test(NAME device_${suite}
           COMMAND ${UMOCKDEV_WRAPPER} $<TARGET_FILE:icocal_device_tests> --gtest_filter=${suite}.*)
  set_tests_properties(device_${suite} PROPERTIES LABELS "device;umockdev" TIMEOUT 60)
endforeach()
