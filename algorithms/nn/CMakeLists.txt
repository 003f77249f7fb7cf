# qwr_nn: Eigen layers, the QWR Q network, the policy network, optimizers, distributions and the
# observation normalizer; matrix products through gemm.h (libxsmm, or Eigen with QWR_PORTABLE)
add_library(qwr_nn activation.cc conv2d.cc dense.cc distributions.cc gemm.cc layer_norm.cc mlp.cc
                   normalizer.cc optimizers.cc policy_network.cc q_network.cc tensor.cc)
target_include_directories(qwr_nn PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(qwr_nn PUBLIC qwr_core Eigen3::Eigen)
target_compile_definitions(qwr_nn PRIVATE QWR_GEMM_ISA="${QWR_ISA_FLAGS}")
if(NOT QWR_PORTABLE)
  target_compile_definitions(qwr_nn PRIVATE QWR_GEMM_LIBXSMM=1)
  target_link_libraries(qwr_nn PRIVATE qwr_libxsmm)
endif()
