qwr_test(ppo_tests SOURCES ppo_test.cc LIBS qwr_algorithms)
