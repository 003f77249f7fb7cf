qwr_test(sac_tests SANITIZER SOURCES sac_test.cc LIBS qwr_algorithms)
