qwr_test(harness_unit_tests SOURCES progress_test.cc verify_test.cc cost_test.cc LIBS qwr_harness)
# acceptance tests of `qwr run`: they spawn the real binary
qwr_test(harness_tests SOURCES run_cli_test.cc LIBS qwr_harness qwr_db)
target_compile_definitions(harness_tests PRIVATE QWR_BINARY="$<TARGET_FILE:qwr>")
add_dependencies(harness_tests qwr)
