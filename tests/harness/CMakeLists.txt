qwr_test(harness_unit_tests SANITIZER SOURCES progress_test.cc verify_test.cc cost_test.cc checkpoint_test.cc
         experiment_test.cc
         LIBS qwr_harness)
# acceptance tests of `qwr run`: they spawn the real binary
qwr_test(harness_tests SANITIZER SOURCES run_cli_test.cc LIBS qwr_harness qwr_db)
target_compile_definitions(harness_tests PRIVATE QWR_BINARY="$<TARGET_FILE:qwr>")
add_dependencies(harness_tests qwr)

# issue 24, item 4: --json on run, eval, db ls and db show; db ls sorted and filtered; run-id
# prefixes; db export --long
add_test(NAME "harness: --json, db ls filters, run-id prefixes and the long CSV are for programs"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/machine_output.sh $<TARGET_FILE:qwr>)
set_tests_properties("harness: --json, db ls filters, run-id prefixes and the long CSV are for programs"
                     PROPERTIES TIMEOUT 180 LABELS harness)

# issue 24, item 6: environment options from --env-set and a sweep entry's env_overrides
add_test(NAME "harness: env options are listed, validated, take effect and move the run id only off their defaults"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/env_options.sh $<TARGET_FILE:qwr>)
set_tests_properties("harness: env options are listed, validated, take effect and move the run id only off their defaults"
                     PROPERTIES TIMEOUT 180 LABELS harness)

# issue 26, item 10: the smaller bad-input cases (escaping, --threads, read-only folders, a folder
# as the sweep file, seed -0, qwr task --quiet, the largest --steps)
add_test(NAME "harness: bad input is refused or handled with a message that names the problem"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bad_input.sh $<TARGET_FILE:qwr>)
set_tests_properties("harness: bad input is refused or handled with a message that names the problem"
                     PROPERTIES TIMEOUT 180 LABELS harness)
