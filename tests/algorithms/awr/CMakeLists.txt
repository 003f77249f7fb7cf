qwr_test(awr_tests SANITIZER SOURCES trax_targets_test.cc table_policy_test.cc value_head_test.cc LIBS
         qwr_algorithms)
