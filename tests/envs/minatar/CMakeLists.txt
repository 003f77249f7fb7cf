qwr_test(envs_minatar_tests
  SOURCES asterix_test.cc breakout_test.cc freeway_test.cc seaquest_test.cc
          space_invaders_test.cc sticky_test.cc
  LIBS qwr_envs_minatar)
