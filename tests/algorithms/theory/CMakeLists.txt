qwr_test(theory_tests SOURCES theorem1_test.cc ALONE theorem2_test.cc LIBS qwr_algorithms)
