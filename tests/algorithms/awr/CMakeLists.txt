qwr_test(awr_tests SOURCES trax_targets_test.cc LIBS qwr_algorithms)
