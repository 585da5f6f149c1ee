# Google Benchmark programs: speed figures, never run as tests. Figures go in docs/.
add_executable(bench_fit bench_fit.cpp)
target_link_libraries(bench_fit PRIVATE icocal_core benchmark::benchmark icocal_warnings)
add_executable(bench_pipeline bench_pipeline.cpp)
target_link_libraries(bench_pipeline PRIVATE icocal_core benchmark::benchmark icocal_warnings)
add_executable(bench_apply bench_apply.cpp)
target_link_libraries(bench_apply PRIVATE icocal_core benchmark::benchmark icocal_warnings)
if(TARGET icocal_device)
  add_executable(bench_device bench_device.cpp)
  target_link_libraries(bench_device PRIVATE icocal_device benchmark::benchmark icocal_warnings util)
  target_compile_definitions(bench_device
    PRIVATE ICOCAL_BENCH_PROFILE_DIR="${PROJECT_SOURCE_DIR}/assets/profiles")
endif()
add_executable(bench_cwa bench_cwa.cpp)
target_link_libraries(bench_cwa PRIVATE icocal_core benchmark::benchmark icocal_warnings)
add_executable(bench_gt3x_bin bench_gt3x_bin.cpp)
target_link_libraries(bench_gt3x_bin PRIVATE icocal_core benchmark::benchmark icocal_warnings
                                             PkgConfig::LIBZIP)
