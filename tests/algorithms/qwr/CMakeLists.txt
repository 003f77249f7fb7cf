qwr_test(qwr_tests SANITIZER SOURCES aggregate_test.cc targets_test.cc sampling_test.cc precision_test.cc
         LIBS qwr_algorithms)
