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
  test_axivity.cpp
  test_umockdev_axivity.cpp
  axivity_emulator.cpp
  test_locale.cpp
  test_noise.cpp
)
pkg_check_modules(UMOCKDEV REQUIRED IMPORTED_TARGET umockdev-1.0)
find_program(UMOCKDEV_WRAPPER umockdev-wrapper REQUIRED)
target_link_libraries(icocal_device_tests PRIVATE icocal_device GTest::gtest_main icocal_warnings util
                      PkgConfig::UMOCKDEV)
target_compile_definitions(icocal_device_tests
  PRIVATE ICOCAL_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
          ICOCAL_PROFILE_DIR_FOR_TESTS="${PROJECT_SOURCE_DIR}/assets/profiles"
          ICOCAL_CORE_TEST_DATA="${PROJECT_SOURCE_DIR}/tests/data")
if(TARGET icocal)
  target_compile_definitions(icocal_device_tests PRIVATE ICOCAL_CLI_FOR_TESTS="$<TARGET_FILE:icocal>")
  add_dependencies(icocal_device_tests icocal)
endif()
gtest_discover_tests(icocal_device_tests
  TEST_FILTER "-Umockdev*:AxivityEmulated.TwelvePoseSessionReachesGoodEnoughAndRestoresTheRate"
  PROPERTIES LABELS device TIMEOUT 60
  DISCOVERY_TIMEOUT 60)

# The 12-pose session on the emulated AX3 runs in wall time (about 30–36 s): its own timeout.
add_test(NAME device_AxivityEmulated_TwelvePoseSession
         COMMAND icocal_device_tests
                 --gtest_filter=AxivityEmulated.TwelvePoseSessionReachesGoodEnoughAndRestoresTheRate)
set_tests_properties(device_AxivityEmulated_TwelvePoseSession PROPERTIES LABELS device TIMEOUT 120)

# Device emulation: the testbed lives in the test process, preloaded by umockdev-wrapper.
foreach(suite UmockdevHid UmockdevUsb UmockdevAxivity)
  add_test(NAME device_${suite}
           COMMAND ${UMOCKDEV_WRAPPER} $<TARGET_FILE:icocal_device_tests> --gtest_filter=${suite}.*)
  # Under ASan the umockdev preload comes before the ASan runtime: allow that.
  set_tests_properties(device_${suite} PROPERTIES LABELS "device;umockdev" TIMEOUT 60
    ENVIRONMENT "ASAN_OPTIONS=verify_asan_link_order=0")
endforeach()

# The CLI against devices: `icocal devices` and `icocal stream` under umockdev-run (recorded
# device + ioctl answers + the script made by data/make_hid_script.py), and on the simulator.
if(TARGET icocal)
  find_program(UMOCKDEV_RUN umockdev-run REQUIRED)
  set(D ${CMAKE_CURRENT_SOURCE_DIR}/data)
  set(HID_MOCK ${UMOCKDEV_RUN} --device ${D}/mu-imu-hid.umockdev
               --ioctl /dev/hidraw0=${D}/hidraw0.ioctl
               --script /dev/hidraw0=${D}/mu-imu-hid-stream.script --)
  add_test(NAME device_cli_devices_hid COMMAND ${HID_MOCK} $<TARGET_FILE:icocal> devices)
  set_tests_properties(device_cli_devices_hid PROPERTIES LABELS "device;umockdev" TIMEOUT 30
    ENVIRONMENT "ASAN_OPTIONS=verify_asan_link_order=0"
    PASS_REGULAR_EXPRESSION "hid:1209:a345:REF-0001 +hid +icocal reference mu-IMU")
  add_test(NAME device_cli_stream_hid
           COMMAND ${HID_MOCK} $<TARGET_FILE:icocal> stream --source hid:1209:a345 --seconds 1 --json)
  set_tests_properties(device_cli_stream_hid PROPERTIES LABELS "device;umockdev" TIMEOUT 30
    ENVIRONMENT "ASAN_OPTIONS=verify_asan_link_order=0"
    PASS_REGULAR_EXPRESSION "\"malformed\": 1,.*\"samples\": 270,.*\"status\": \"streaming\"")
  add_test(NAME device_cli_stream_sim
           COMMAND $<TARGET_FILE:icocal> stream --source sim:2 --seconds 1 --json)
  set_tests_properties(device_cli_stream_sim PROPERTIES LABELS device TIMEOUT 30
    PASS_REGULAR_EXPRESSION "\"dropped\": 0,.*\"rate_hz\": 100\\.0.*\"status\": \"streaming\"")
  add_test(NAME device_cli_stream_bad_source
           COMMAND $<TARGET_FILE:icocal> stream --source hid:zz:1 --seconds 1)
  set_tests_properties(device_cli_stream_bad_source PROPERTIES LABELS device TIMEOUT 30
    PASS_REGULAR_EXPRESSION "expected VID:PID as two hex numbers")
endif()
