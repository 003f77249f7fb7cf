qwr_test(sac_tests SOURCES sac_test.cc LIBS qwr_algorithms)
