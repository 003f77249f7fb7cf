# libFuzzer targets (clang only): the sweep file parser, the --set parser and the checkpoint
# reader. scripts/test.sh builds them in its sanitizer build (-DQWR_FUZZ=ON, which also adds
# libFuzzer's coverage hooks to every object: cmake/CompilerFlags.cmake) and runs each for a
# few seconds; a crash found becomes a regression input in tests/fuzz/regressions/<target>/,
# replayed by ctest.
if(QWR_FUZZ)
  function(qwr_fuzz name)
    cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
    add_executable(${name} ${F_SOURCES})
    target_link_libraries(${name} PRIVATE ${F_LIBS})
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    set_property(GLOBAL APPEND PROPERTY QWR_SANITIZER_TARGETS ${name})
    # the regression inputs (and the seed corpus) replay as a plain test
    set(inputs ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
    if(EXISTS ${inputs})
      add_test(NAME "fuzz: ${name} replays its regression inputs"
               COMMAND ${name} -runs=0 ${inputs})
      set_tests_properties("fuzz: ${name} replays its regression inputs" PROPERTIES LABELS fuzz)
    endif()
  endfunction()
  qwr_fuzz(fuzz_sweep_spec SOURCES fuzz_sweep_spec.cc LIBS qwr_sweeps)
  qwr_fuzz(fuzz_set SOURCES fuzz_set.cc LIBS qwr_algorithms qwr_core)
  qwr_fuzz(fuzz_checkpoint SOURCES fuzz_checkpoint.cc LIBS qwr_harness)
endif()
