# libFuzzer targets (clang, -DICOCAL_FUZZ=ON). Each runs for a bounded time as a ctest,
# starting from its seed folders (read only); what it finds goes to a corpus in the build tree.
#   icocal_add_fuzzer(NAME SOURCE [SEEDS DIR...] LIBS LIB...)
set(ICOCAL_FUZZ_SECONDS 20 CACHE STRING "Seconds each fuzz target runs under ctest")
function(icocal_add_fuzzer name source)
  cmake_parse_arguments(PARSE_ARGV 2 arg "" "" "SEEDS;LIBS")
  add_executable(${name} ${source})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${name} PRIVATE ${arg_LIBS})
  set(corpus ${CMAKE_CURRENT_BINARY_DIR}/corpus/${name})
  file(MAKE_DIRECTORY ${corpus})
  add_test(NAME ${name}
           COMMAND ${name} -max_total_time=${ICOCAL_FUZZ_SECONDS} -rss_limit_mb=2048
                   -print_final_stats=1 ${corpus} ${arg_SEEDS})
  set_tests_properties(${name} PROPERTIES LABELS fuzz TIMEOUT 300)
endfunction()
set(seeds ${CMAKE_CURRENT_SOURCE_DIR}/seeds)

# Registered by the folders they test:
if(TARGET icocal_device)
  icocal_add_fuzzer(fuzz_device_report fuzz_device_report.cpp LIBS icocal_device)
  icocal_add_fuzzer(fuzz_device_line fuzz_device_line.cpp SEEDS ${seeds}/device_line
                    LIBS icocal_device)
  icocal_add_fuzzer(fuzz_device_profile fuzz_device_profile.cpp
                    SEEDS ${PROJECT_SOURCE_DIR}/assets/profiles LIBS icocal_device)
endif()
# The calibration-file reader and the recording reader (their sources compiled in, so
# libFuzzer sees their coverage).
icocal_add_fuzzer(fuzz_calibration_file fuzz_calibration_file.cpp SEEDS ${PROJECT_SOURCE_DIR}/tests/data
                  LIBS icocal_core)
target_sources(fuzz_calibration_file PRIVATE ${PROJECT_SOURCE_DIR}/core/files/calibration_file.cpp)
target_compile_definitions(fuzz_calibration_file PRIVATE
  ICOCAL_GOLDEN_PATH="${PROJECT_SOURCE_DIR}/tests/data/golden.icocal.json")
icocal_add_fuzzer(fuzz_recording fuzz_recording.cpp SEEDS ${seeds}/recording LIBS icocal_core)
target_sources(fuzz_recording PRIVATE ${PROJECT_SOURCE_DIR}/core/files/recording.cpp)
# The session journal, replayed into a session as the app reopens it after a crash.
icocal_add_fuzzer(fuzz_journal fuzz_journal.cpp SEEDS ${seeds}/journal LIBS icocal_core)
# The .gt3x and GENEActiv readers (their sources compiled in, the rest of core from the
# library, since openFormatReader needs every reader), seeded with the sample files in tests/data.
icocal_add_fuzzer(fuzz_gt3x fuzz_gt3x.cpp SEEDS ${PROJECT_SOURCE_DIR}/tests/data LIBS icocal_core)
icocal_add_fuzzer(fuzz_geneactiv fuzz_geneactiv.cpp SEEDS ${PROJECT_SOURCE_DIR}/tests/data
                  LIBS icocal_core)
target_sources(fuzz_gt3x PRIVATE ${PROJECT_SOURCE_DIR}/core/files/gt3x_reader.cpp)
target_sources(fuzz_geneactiv PRIVATE ${PROJECT_SOURCE_DIR}/core/files/geneactiv_reader.cpp)
# The .cwa reader, seeded with the head of each shared .cwa sample file.
icocal_add_fuzzer(fuzz_cwa fuzz_cwa.cpp SEEDS ${seeds}/cwa LIBS icocal_core)
target_sources(fuzz_cwa PRIVATE ${PROJECT_SOURCE_DIR}/core/files/cwa_reader.cpp
                                ${PROJECT_SOURCE_DIR}/core/files/cwa_format.cpp)
