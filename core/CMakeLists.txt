# icocal_core: the calibration engine. Eigen, the standard library, nlohmann-json and libzip
# (the .gt3x container) only:
# nothing here includes GL, ImGui, GLFW, hidapi or libusb.
#
# Three rooms, each including only its own headers and those of the rooms below it:
#   model/    the model, the estimators, the design of experiments     (Eigen only)
#   capture/  samples, stillness, sessions, the journal, the simulator (model)
#   files/    recordings, the calibration file, exports, the report    (model, capture)
# so the direction is files → capture → model; tests/core/test_rooms checks it.
add_library(icocal_core STATIC
  model/model.cpp
  model/design.cpp
  model/fit.cpp
  model/autocal_fit.cpp
  model/gravity.cpp
  model/outliers.cpp
  model/gyro_model.cpp
  model/gyro_fit.cpp
  capture/simulator.cpp
  capture/stillness.cpp
  capture/free_living.cpp
  capture/epoch_finder.cpp
  capture/session.cpp
  capture/journal.cpp
  capture/durable.cpp
  capture/gyro_turns.cpp
  capture/gyro_simulator.cpp
  files/recording.cpp
  files/calibration_file.cpp
  files/gyro_block.cpp
  files/export.cpp
  files/report.cpp
  files/report_figures.cpp
  files/fit_json.cpp
  files/format_reader.cpp
  files/cwa_format.cpp
  files/cwa_reader.cpp
  files/cwa_writer.cpp
  files/gt3x_reader.cpp
  files/geneactiv_reader.cpp
  files/axivity_key.cpp
  files/autocal_run.cpp
  files/recording_base.cpp
  files/recording_summary.cpp
  files/design_json.cpp
  files/calibrate_run.cpp
)
target_include_directories(icocal_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(icocal_core
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE icocal_warnings FastFloat::fast_float Threads::Threads PkgConfig::LIBZIP)
target_compile_definitions(icocal_core PUBLIC ICOCAL_VERSION="${PROJECT_VERSION}")
