# `import icocal`: the pybind11 module `icocal._native` and the package around it, built into
# <build>/python/icocal (importable with PYTHONPATH=<build>/python, as the tests do) and
# installed into the interpreter's site-packages of the install prefix (docs/python.md).
#
# Debian's interpreter, /usr/bin/python3, unless -DPython3_EXECUTABLE says otherwise: a python3
# earlier on PATH (pyenv) may have no NumPy, or another ABI.
set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the module is built for")
find_package(Python3 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.6 CONFIG REQUIRED)

# The module is a shared object: the static core goes into it, so it is position-independent.
set_target_properties(icocal_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

set(icocal_python_dir ${PROJECT_BINARY_DIR}/python/icocal)
pybind11_add_module(icocal_native MODULE
  src/module.cpp
  src/errors.cpp
  src/columns.cpp
  src/to_python.cpp
  src/array_recording.cpp
  src/calibration.cpp
)
target_link_libraries(icocal_native PRIVATE icocal_core icocal_warnings)
set_target_properties(icocal_native PROPERTIES
  OUTPUT_NAME _native
  LIBRARY_OUTPUT_DIRECTORY ${icocal_python_dir})
configure_file(icocal/__init__.py ${icocal_python_dir}/__init__.py COPYONLY)

# Where the package goes under the install prefix, decided at install time (the prefix is
# often given then: `cmake --install build --prefix ~/.local`): Debian's own interpreter reads
# /usr/lib/python3/dist-packages, /usr/local/lib/python3.X/dist-packages and, for a user,
# ~/.local/lib/python3.X/site-packages. -DICOCAL_PYTHON_INSTALL_DIR=DIR (relative to the
# prefix) overrides it.
set(ICOCAL_PYTHON_INSTALL_DIR "" CACHE STRING
    "Install directory of the icocal package, relative to the prefix (default: by the prefix)")
set(py_version ${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR})
install(CODE "
  set(icocal_python_install_dir \"${ICOCAL_PYTHON_INSTALL_DIR}\")
  if(NOT icocal_python_install_dir)
    # CPack installs into <staging>/usr: a prefix ending in /usr is the system's.
    if(CMAKE_INSTALL_PREFIX MATCHES \"/usr$\")
      set(icocal_python_install_dir lib/python3/dist-packages)
    elseif(CMAKE_INSTALL_PREFIX MATCHES \"/usr/local$\")
      set(icocal_python_install_dir lib/python${py_version}/dist-packages)
    else()
      set(icocal_python_install_dir lib/python${py_version}/site-packages)
    endif()
  endif()")
install(TARGETS icocal_native LIBRARY DESTINATION "\${icocal_python_install_dir}/icocal")
install(FILES icocal/__init__.py DESTINATION "\${icocal_python_install_dir}/icocal")

if(ICOCAL_BUILD_TESTS)
  # One ctest test per pytest file, run by the same interpreter against the build tree.
  file(GLOB icocal_pytest_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
  set(pytest_env
    PYTHONPATH=${PROJECT_BINARY_DIR}/python
    PYTHONDONTWRITEBYTECODE=1
    ICOCAL_CLI=$<TARGET_FILE:icocal>
    ICOCAL_TEST_DATA_DIR=${PROJECT_SOURCE_DIR}/tests/data)
  foreach(file ${icocal_pytest_files})
    get_filename_component(name ${file} NAME_WE)
    add_test(NAME python.${name}
             COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${file})
    set_tests_properties(python.${name} PROPERTIES ENVIRONMENT "${pytest_env}" LABELS python
                         TIMEOUT 300)
  endforeach()
endif()

# For the Debian package's Depends (packaging/): the interpreter the module is built for.
set(ICOCAL_PYTHON_MAJOR ${Python3_VERSION_MAJOR} PARENT_SCOPE)
set(ICOCAL_PYTHON_MINOR ${Python3_VERSION_MINOR} PARENT_SCOPE)
