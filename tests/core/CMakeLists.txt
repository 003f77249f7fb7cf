qwr_test(core_tests SANITIZER SOURCES rng_test.cc params_test.cc hash_test.cc serialize_test.cc spaces_test.cc
         strings_test.cc provenance_test.cc json_test.cc count_test.cc clock_test.cc
         LIBS qwr_core)
