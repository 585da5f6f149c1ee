# `icocal`, the command-line tool: one file per subcommand, registered in icocal.cpp.
add_executable(icocal
  icocal.cpp
  cmd_design.cpp
  cmd_fit.cpp
  cmd_apply.cpp
  cmd_info.cpp
  cmd_export.cpp
  cmd_report.cpp
  cmd_calibrate.cpp
  cmd_inspect.cpp
  cmd_convert.cpp
  cmd_demo.cpp
  cmd_autocal.cpp
  cmd_simulate.cpp
  verdict_options.cpp
  gyro_output.cpp
)
target_link_libraries(icocal PRIVATE icocal_core CLI11::CLI11 icocal_warnings Threads::Threads)
if(ICOCAL_BUILD_DEVICES)
  target_compile_definitions(icocal PRIVATE ICOCAL_WITH_DEVICES=1)
  target_sources(icocal PRIVATE cmd_devices.cpp cmd_send.cpp)
  target_link_libraries(icocal PRIVATE icocal_device)
endif()

# `icocal-app`, the guided calibration desktop app.
if(TARGET icocal_ui)
  add_executable(icocal-app icocal_app.cpp)
  target_link_libraries(icocal-app PRIVATE icocal_ui CLI11::CLI11 icocal_warnings)
  install(TARGETS icocal-app RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
install(TARGETS icocal RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
