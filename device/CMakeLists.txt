# icocal_device: ImuSource and its sources (simulator, replay, HID, USB, serial), device
# profiles and report/line parsers. Links core PUBLIC (its headers use core types).
pkg_check_modules(HIDAPI_HIDRAW REQUIRED IMPORTED_TARGET hidapi-hidraw)
pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET libusb-1.0)
pkg_check_modules(LIBSERIALPORT REQUIRED IMPORTED_TARGET libserialport)

add_library(icocal_device STATIC
  source.cpp
  sim_source.cpp
  replay_source.cpp
  recorder.cpp
  profile.cpp
  report_parser.cpp
  line_parser.cpp
  serial_source.cpp
  profiled_source.cpp
  hid_source.cpp
  usb_source.cpp
  axivity_port.cpp
  axivity_source.cpp
)
target_link_libraries(icocal_device
  PUBLIC icocal_core Threads::Threads
  PRIVATE icocal_warnings nlohmann_json::nlohmann_json PkgConfig::HIDAPI_HIDRAW PkgConfig::LIBUSB
          PkgConfig::LIBSERIALPORT)
# Profiles: an installed program finds them relative to itself; a build tree uses the sources'.
file(RELATIVE_PATH installed_profiles ${CMAKE_INSTALL_FULL_BINDIR}
     ${CMAKE_INSTALL_FULL_DATADIR}/icocal/profiles)
target_compile_definitions(icocal_device
  PRIVATE ICOCAL_PROFILE_DIR="${PROJECT_SOURCE_DIR}/assets/profiles"
          ICOCAL_INSTALLED_PROFILE_DIR="${installed_profiles}")
