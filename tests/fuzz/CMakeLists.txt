# libFuzzer targets (clang, -DICOCAL_FUZZ=ON). Each runs for a bounded time as a ctest.
#   icocal_add_fuzzer(NAME SOURCE LIBS...)
set(ICOCAL_FUZZ_SECONDS 20 CACHE STRING "Seconds each fuzz target runs under ctest")
function(icocal_add_fuzzer name source)
  add_executable(${name} ${source})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${name} PRIVATE ${ARGN})
  add_test(NAME ${name}
           COMMAND ${name} -max_total_time=${ICOCAL_FUZZ_SECONDS} -rss_limit_mb=2048
                   -print_final_stats=1)
  set_tests_properties(${name} PROPERTIES LABELS fuzz TIMEOUT 300)
endfunction()

# Registered by the folders they test:
if(TARGET icocal_device)
  icocal_add_fuzzer(fuzz_device_report fuzz_device_report.cpp icocal_device)
  icocal_add_fuzzer(fuzz_device_line fuzz_device_line.cpp icocal_device)
  icocal_add_fuzzer(fuzz_device_profile fuzz_device_profile.cpp icocal_device)
endif()
# The calibration-file reader and the recording reader (their sources compiled in, so
# libFuzzer sees their coverage).
icocal_add_fuzzer(fuzz_calibration_file fuzz_calibration_file.cpp icocal_core)
target_sources(fuzz_calibration_file PRIVATE ${PROJECT_SOURCE_DIR}/core/calibration_file.cpp)
target_compile_definitions(fuzz_calibration_file PRIVATE
  ICOCAL_GOLDEN_PATH="${PROJECT_SOURCE_DIR}/tests/data/golden.icocal.json")
icocal_add_fuzzer(fuzz_recording fuzz_recording.cpp icocal_core)
target_sources(fuzz_recording PRIVATE ${PROJECT_SOURCE_DIR}/core/recording.cpp)
