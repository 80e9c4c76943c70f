# Fuzzing (docs/fuzzing.md). The checks are a plain library, built in every configuration:
# the tests' Fuzz.CorpusReplays runs every committed corpus file through them. The libFuzzer
# executables exist only with OPH_FUZZ=ON (clang; the top-level CMakeLists.txt compiles every
# library with -fsanitize=fuzzer-no-link,address,undefined then).

# Only the modules the readers live in, so a fuzz build compiles no session, app or GL code.
oph_module(oph_fuzz_checks fuzz SOURCES ${CMAKE_SOURCE_DIR}/fuzz/fuzz_checks.cpp
  DEPS oph_engine oph_devices oph_spidar oph_spidar_uart oph_haptic_scene)

if(OPH_FUZZ)
  # fuzz/fuzz_<name>.cpp, seeds in fuzz/corpus/<name>/ (the order .ci/fuzz runs them in)
  set(OPH_FUZZ_TARGETS scene mesh trajectory spidar_frame uart_reply)
  foreach(name IN LISTS OPH_FUZZ_TARGETS)
    add_executable(fuzz_${name} ${CMAKE_SOURCE_DIR}/fuzz/fuzz_${name}.cpp)
    target_link_libraries(fuzz_${name} PRIVATE oph_fuzz_checks)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    set_target_properties(fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})  # build-fuzz/fuzz_NAME
    list(APPEND OPH_FUZZ_EXECUTABLES fuzz_${name})
  endforeach()
  # `cmake --build build-fuzz --target fuzz_all` builds the fuzzers and nothing else
  add_custom_target(fuzz_all DEPENDS ${OPH_FUZZ_EXECUTABLES})
endif()
