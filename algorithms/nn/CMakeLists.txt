# qwr_nn: Eigen layers, the QWR Q network, the policy network, optimizers, distributions and the
# observation normalizer; matrix products through gemm.h (libxsmm, or Eigen with QWR_PORTABLE)
add_library(qwr_nn activation.cc conv2d.cc dense.cc distributions.cc gemm.cc layer_norm.cc mlp.cc
                   normalizer.cc optimizers.cc policy_network.cc q_network.cc tensor.cc)
target_include_directories(qwr_nn PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(qwr_nn PUBLIC qwr_core Eigen3::Eigen)
target_compile_definitions(qwr_nn PRIVATE QWR_GEMM_ISA="${QWR_ISA_FLAGS}")
if(NOT QWR_PORTABLE)
  target_compile_definitions(qwr_nn PRIVATE QWR_GEMM_LIBXSMM=1)
  # libxsmm's BLAS fallbacks are never called (MatMul uses its JIT kernels or Eigen), so they
  # link against libxsmm's stubs; a binary that has a real BLAS (the libtorch peer) must not get
  # the stubs, which would take the place of its sgemm_
  if(QWR_BENCH_LIBTORCH)
    find_package(BLAS REQUIRED)
    target_link_libraries(qwr_nn PRIVATE PkgConfig::libxsmm BLAS::BLAS)
  else()
    target_link_libraries(qwr_nn PRIVATE PkgConfig::libxsmm ${QWR_XSMMNOBLAS_LIB})
  endif()
endif()
