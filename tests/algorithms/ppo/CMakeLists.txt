qwr_test(ppo_tests SANITIZER SOURCES ppo_test.cc LIBS qwr_algorithms)
