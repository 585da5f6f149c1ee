# The Debian package: `cmake --build build --target package` makes icocal_VERSION_ARCH.deb with
# both programs, the device profiles, the udev rule (active: /usr/lib/udev/rules.d), the desktop
# entry and icon, man pages made from the programs' own help, and the Python module; the
# shared-library dependencies are computed by dpkg-shlibdeps. docs/python.md and the README say
# how to install it; tests: package.deb (test_package.sh).

# Man pages from the programs' --help (help2man), so they never drift from the programs.
find_program(ICOCAL_HELP2MAN help2man)
if(NOT ICOCAL_HELP2MAN)
  message(FATAL_ERROR "help2man not found: run scripts/setup (it installs Debian's help2man)")
endif()
set(man_dir ${PROJECT_BINARY_DIR}/man)
set(man_pages ${man_dir}/icocal.1.gz)
add_custom_command(
  OUTPUT ${man_dir}/icocal.1.gz
  COMMAND ${CMAKE_COMMAND} -E make_directory ${man_dir}
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/man_page.sh ${ICOCAL_HELP2MAN} $<TARGET_FILE:icocal>
          ${man_dir}/icocal.1.gz "calibrate wearable accelerometers (Ye & Su 2015)" --subcommands
  DEPENDS icocal ${CMAKE_CURRENT_SOURCE_DIR}/man_page.sh
  COMMENT "Man page icocal.1 from icocal --help" VERBATIM)
if(TARGET icocal-app)
  list(APPEND man_pages ${man_dir}/icocal-app.1.gz)
  add_custom_command(
    OUTPUT ${man_dir}/icocal-app.1.gz
    COMMAND ${CMAKE_COMMAND} -E make_directory ${man_dir}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/man_page.sh ${ICOCAL_HELP2MAN}
            $<TARGET_FILE:icocal-app> ${man_dir}/icocal-app.1.gz
            "guided accelerometer calibration at a desk, 12 poses of an icosahedron"
    DEPENDS icocal-app ${CMAKE_CURRENT_SOURCE_DIR}/man_page.sh
    COMMENT "Man page icocal-app.1 from icocal-app --help" VERBATIM)
endif()
add_custom_target(icocal_man_pages ALL DEPENDS ${man_pages})
install(FILES ${man_pages} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)

# A system install (the package, or --prefix /usr) makes the udev rule active; other prefixes
# keep only the copy in share/icocal/udev (docs/devices.md says where to copy it).
install(CODE "
  if(CMAKE_INSTALL_PREFIX MATCHES \"/usr$\")  # CPack's <staging>/usr too
    file(INSTALL \"${PROJECT_SOURCE_DIR}/assets/udev/70-icocal.rules\"
         DESTINATION \"\${CMAKE_INSTALL_PREFIX}/lib/udev/rules.d\")
  endif()")

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME icocal)
set(CPACK_PACKAGE_VENDOR "icocal")
set(CPACK_PACKAGE_CONTACT "icocal maintainers <icocal@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "calibrate wearable accelerometers at a desk or from free-living recordings")
set(CPACK_PACKAGE_DESCRIPTION
    "icocal fits the 9-parameter accelerometer model A = S (V + O) from 12 poses of an\n"
    "icosahedron held at a desk (Ye & Su 2015), or from the still moments of days of wear\n"
    "(.cwa, .gt3x, GENEActiv .bin, CSV), and says how good the calibration is. The package\n"
    "has the command-line tool icocal, the desktop app icocal-app, their device profiles and\n"
    "udev rule, man pages, and the Python module (import icocal).")
string(REPLACE ";" "" CPACK_PACKAGE_DESCRIPTION "${CPACK_PACKAGE_DESCRIPTION}")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # icocal_0.1.0_amd64.deb
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# The module is built for this interpreter's ABI and imports NumPy; pandas only for as_frame.
if(TARGET icocal_native)
  set(py "${ICOCAL_PYTHON_MAJOR}.${ICOCAL_PYTHON_MINOR}")
  math(EXPR py_next "${ICOCAL_PYTHON_MINOR} + 1")
  set(CPACK_DEBIAN_PACKAGE_DEPENDS
      "python3 (>= ${py}), python3 (<< ${ICOCAL_PYTHON_MAJOR}.${py_next}), python3-numpy")
  set(CPACK_DEBIAN_PACKAGE_SUGGESTS "python3-pandas, python3-matplotlib")
endif()
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${CMAKE_CURRENT_SOURCE_DIR}/postinst ${CMAKE_CURRENT_SOURCE_DIR}/prerm
    ${CMAKE_CURRENT_SOURCE_DIR}/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
# Only what `cmake --install` installs; nothing from the build or source trees besides.
set(CPACK_SOURCE_GENERATOR "")
include(CPack)

if(ICOCAL_BUILD_TESTS AND NOT ICOCAL_SANITIZE)
  # Builds the package from this (release) build, checks its contents, installs it, runs the
  # installed programs and module outside the build tree, removes it and checks nothing is
  # left. Needs root or password-less sudo (as scripts/setup does).
  add_test(NAME package.deb
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_package.sh ${CMAKE_COMMAND}
                   ${PROJECT_BINARY_DIR} ${PROJECT_VERSION})
  set_tests_properties(package.deb PROPERTIES LABELS package TIMEOUT 600 RUN_SERIAL ON)
endif()
