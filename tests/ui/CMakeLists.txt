# icocal_ui_tests: UI logic without GL (shortcuts, camera, heat map, capture flow, panels
# against a mock renderer), and the GUI tests that run icocal-app on an Xvfb server of their
# own (x_server.cpp) and check the picture it renders.
if(NOT TARGET icocal_ui OR NOT TARGET icocal-app)
  return()
endif()
find_program(ICOCAL_XVFB Xvfb REQUIRED)
find_program(ICOCAL_XDOTOOL xdotool REQUIRED)
find_program(ICOCAL_DBUS_DAEMON dbus-daemon REQUIRED)  # the portal test's own session bus  # the end-to-end test's X input events
add_executable(icocal_ui_tests
  test_shortcuts.cpp
  test_geometry.cpp
  test_heat_map.cpp
  test_settings.cpp
  test_capture_flow.cpp
  test_panels.cpp
  test_gui_xvfb.cpp
  test_gui_e2e.cpp
  test_held_sensor.cpp
  test_sessions.cpp
  test_recording_start.cpp
  test_portal_dialog.cpp
  test_axivity_app.cpp
  ${PROJECT_SOURCE_DIR}/tests/device/axivity_emulator.cpp
  x_server.cpp
)
pkg_check_modules(UI_UMOCKDEV REQUIRED IMPORTED_TARGET umockdev-1.0)
find_program(UMOCKDEV_WRAPPER umockdev-wrapper REQUIRED)
target_include_directories(icocal_ui_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/device)
target_link_libraries(icocal_ui_tests PRIVATE icocal_ui GTest::gtest_main icocal_warnings PkgConfig::GIO
                      PkgConfig::UI_UMOCKDEV util)
target_compile_definitions(icocal_ui_tests PRIVATE
  ICOCAL_APP_PATH="$<TARGET_FILE:icocal-app>"
  ICOCAL_SHADER_DIR="${PROJECT_SOURCE_DIR}/shaders")
add_dependencies(icocal_ui_tests icocal-app)
if(ICOCAL_SANITIZE)
  # Keeps Mesa's software driver mapped until LeakSanitizer's check at exit (see runApp).
  find_file(ICOCAL_GL_DRIVER swrast_dri.so
            PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/dri /usr/lib/dri REQUIRED NO_DEFAULT_PATH)
  target_compile_definitions(icocal_ui_tests PRIVATE ICOCAL_GL_DRIVER_PRELOAD="${ICOCAL_GL_DRIVER}")
endif()
gtest_discover_tests(icocal_ui_tests TEST_FILTER "-Umockdev*"
  PROPERTIES LABELS ui TIMEOUT 600 DISCOVERY_TIMEOUT 60)
# The app with an Axivity AX3 in emulated sysfs: the testbed lives in the test process,
# preloaded by umockdev-wrapper (tests/device/ax3_umockdev.hpp).
add_test(NAME ui_UmockdevAxivityApp
         COMMAND ${UMOCKDEV_WRAPPER} $<TARGET_FILE:icocal_ui_tests> --gtest_filter=UmockdevAxivityApp.*)
set_tests_properties(ui_UmockdevAxivityApp PROPERTIES LABELS "ui;umockdev" TIMEOUT 120
  ENVIRONMENT "ASAN_OPTIONS=verify_asan_link_order=0")
