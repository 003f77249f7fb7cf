qwr_test(envs_toy_tests SOURCES chain_test.cc point_mass_test.cc LIBS qwr_envs_toy)
