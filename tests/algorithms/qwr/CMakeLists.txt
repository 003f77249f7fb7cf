# theorem2_test.cc: Theorem 2 on the enumerated chain, as `qwr report` computes it (its chain is
# envs/toy's)
qwr_test(qwr_tests SANITIZER SOURCES aggregate_test.cc targets_test.cc sampling_test.cc precision_test.cc
         theorem2_test.cc LIBS qwr_algorithms qwr_envs_toy)
