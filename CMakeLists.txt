cmake_minimum_required(VERSION 3.25)
project(icocal VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Every option is prefixed ICOCAL_ and printed.
macro(icocal_option name help default)
  option(${name} "${help}" ${default})
  message(STATUS "${name} = ${${name}}  (${help})")
endmacro()
icocal_option(ICOCAL_BUILD_TESTS "GoogleTest suites under tests/" ON)
icocal_option(ICOCAL_BUILD_BENCH "Google Benchmark programs under bench/" ON)
icocal_option(ICOCAL_BUILD_GUI "The desktop app (GLFW, ImGui, OpenGL)" ON)
icocal_option(ICOCAL_BUILD_DEVICES "HID, USB and serial sources" ON)
icocal_option(ICOCAL_SANITIZE "AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
icocal_option(ICOCAL_FUZZ "libFuzzer targets (needs clang)" OFF)
icocal_option(ICOCAL_BUILD_PYTHON "The Python module `import icocal` (pybind11)" ON)

add_library(icocal_warnings INTERFACE)
target_compile_options(icocal_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                                                  -Wnon-virtual-dtor -Wconversion-null)
if(ICOCAL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "ICOCAL_FUZZ needs clang: configure with -DCMAKE_CXX_COMPILER=clang++ "
                        "-DCMAKE_C_COMPILER=clang")
  endif()
  # Libraries get coverage instrumentation; each fuzz target links the libFuzzer driver.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(ICOCAL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

include(GNUInstallDirs)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(FastFloat REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
# The ActiGraph .gt3x container (a ZIP archive), read entry by entry (Debian libzip-dev).
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)

add_subdirectory(core)
if(ICOCAL_BUILD_DEVICES)
  if(EXISTS ${PROJECT_SOURCE_DIR}/device/CMakeLists.txt)
    add_subdirectory(device)
  endif()
endif()
if(ICOCAL_BUILD_GUI)
  if(EXISTS ${PROJECT_SOURCE_DIR}/ui/CMakeLists.txt)
    add_subdirectory(ui)
  endif()
endif()
add_subdirectory(app)

# `cmake --install build [--prefix DIR]`: the programs, the device profiles they look for in
# <prefix>/share/icocal/profiles, the udev rules (docs/devices.md says where to copy them), the
# desktop entry and the icon.
install(DIRECTORY assets/profiles/ DESTINATION ${CMAKE_INSTALL_DATADIR}/icocal/profiles
        FILES_MATCHING PATTERN "*.json")
install(FILES assets/udev/70-icocal.rules DESTINATION ${CMAKE_INSTALL_DATADIR}/icocal/udev)
if(TARGET icocal-app)
  install(FILES assets/icocal.desktop DESTINATION ${CMAKE_INSTALL_DATADIR}/applications)
  install(FILES assets/icocal.svg DESTINATION ${CMAKE_INSTALL_DATADIR}/icons/hicolor/scalable/apps)
endif()

if(ICOCAL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(ICOCAL_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
# After enable_testing(): its pytest files are ctest tests. Not in the sanitizer and fuzzing
# builds: an instrumented module in Debian's uninstrumented interpreter is a configuration of
# its own (docs/python.md); the engine it calls is the core those builds test.
if(ICOCAL_BUILD_PYTHON AND NOT ICOCAL_FUZZ AND NOT ICOCAL_SANITIZE)
  add_subdirectory(python)
endif()
# Man pages and the Debian package (`--target package`), after everything it installs; from
# the release build only (the package is what users install).
if(NOT ICOCAL_FUZZ AND NOT ICOCAL_SANITIZE)
  add_subdirectory(packaging)
endif()
