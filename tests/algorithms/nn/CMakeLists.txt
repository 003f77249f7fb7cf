qwr_test(nn_tests SANITIZER SOURCES distributions_test.cc layers_test.cc normalizer_test.cc
                          optimizers_test.cc q_network_test.cc gemm_test.cc
                          q_network_backend_test.cc LIBS qwr_nn)
