# icocal_core: the calibration engine. Eigen, the standard library and nlohmann-json only:
# nothing here includes GL, ImGui, GLFW, hidapi or libusb.
add_library(icocal_core STATIC
  model.cpp
  design.cpp
  fit.cpp
  recording.cpp
  calibration_file.cpp
  export.cpp
  report.cpp
  simulator.cpp
  stillness.cpp
  session.cpp
  journal.cpp
  durable.cpp
  fit_json.cpp
)
target_include_directories(icocal_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(icocal_core
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE icocal_warnings FastFloat::fast_float Threads::Threads)
target_compile_definitions(icocal_core PUBLIC ICOCAL_VERSION="${PROJECT_VERSION}")
