# Google Benchmark microbenchmarks; each *_benchmark.cc is its own binary, owned by its issue.
set(_qwr_bench_libs_env_step qwr_envs_mujoco qwr_envs_minatar qwr_envs_toy)
set(_qwr_bench_libs_critic_step qwr_algorithms)
set(_qwr_bench_libs_sac_step qwr_algorithms)
foreach(name env_step critic_step sac_step)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${name}_benchmark.cc)
    add_executable(${name}_benchmark ${name}_benchmark.cc)
    target_link_libraries(${name}_benchmark PRIVATE benchmark::benchmark ${_qwr_bench_libs_${name}})
  endif()
endforeach()

# the raw GEMM of the backends: Eigen, and libxsmm unless QWR_PORTABLE; the peers (OpenBLAS,
# BLIS, oneDNN) only with QWR_BENCH_PEERS=ON, whatever else is installed
add_executable(gemm_backend_benchmark gemm_backend_benchmark.cc)
target_link_libraries(gemm_backend_benchmark PRIVATE benchmark::benchmark qwr_nn)
if(QWR_BENCH_PEERS)
  set(_qwr_peers_hint "install the benchmark peers with scripts/setup.sh --bench-peers, or "
                      "configure without -DQWR_BENCH_PEERS=ON")
  find_library(QWR_BENCH_OPENBLAS_LIB openblas)
  find_path(QWR_BENCH_OPENBLAS_INC cblas.h PATH_SUFFIXES x86_64-linux-gnu/openblas-pthread)
  if(NOT QWR_BENCH_OPENBLAS_LIB OR NOT QWR_BENCH_OPENBLAS_INC)
    message(FATAL_ERROR "QWR_BENCH_PEERS: OpenBLAS (libopenblas, cblas.h) not found: "
                        ${_qwr_peers_hint})
  endif()
  target_link_libraries(gemm_backend_benchmark PRIVATE ${QWR_BENCH_OPENBLAS_LIB})
  target_include_directories(gemm_backend_benchmark PRIVATE ${QWR_BENCH_OPENBLAS_INC})
  target_compile_definitions(gemm_backend_benchmark PRIVATE QWR_BENCH_HAVE_OPENBLAS=1)
  find_library(QWR_BENCH_BLIS_LIB blis PATH_SUFFIXES blis-openmp)
  find_path(QWR_BENCH_BLIS_INC blis.h PATH_SUFFIXES x86_64-linux-gnu/blis-openmp)
  if(NOT QWR_BENCH_BLIS_LIB OR NOT QWR_BENCH_BLIS_INC)
    message(FATAL_ERROR "QWR_BENCH_PEERS: BLIS (libblis, blis.h) not found: " ${_qwr_peers_hint})
  endif()
  # BLIS's own API only (bli_*), linked after OpenBLAS so that cblas_sgemm stays OpenBLAS's
  target_link_libraries(gemm_backend_benchmark PRIVATE ${QWR_BENCH_BLIS_LIB})
  target_include_directories(gemm_backend_benchmark PRIVATE ${QWR_BENCH_BLIS_INC})
  target_compile_definitions(gemm_backend_benchmark PRIVATE QWR_BENCH_HAVE_BLIS=1)
  # not Debian's dnnl-config.cmake: it requires the OpenCL headers of the GPU runtime
  find_library(QWR_BENCH_DNNL_LIB dnnl)
  find_path(QWR_BENCH_DNNL_INC oneapi/dnnl/dnnl.hpp)
  find_package(OpenMP COMPONENTS CXX)
  if(NOT QWR_BENCH_DNNL_LIB OR NOT QWR_BENCH_DNNL_INC OR NOT OpenMP_CXX_FOUND)
    message(FATAL_ERROR "QWR_BENCH_PEERS: oneDNN (libdnnl, oneapi/dnnl/dnnl.hpp) or OpenMP not "
                        "found: " ${_qwr_peers_hint})
  endif()
  target_link_libraries(gemm_backend_benchmark PRIVATE ${QWR_BENCH_DNNL_LIB} OpenMP::OpenMP_CXX)
  target_compile_definitions(gemm_backend_benchmark PRIVATE QWR_BENCH_HAVE_DNNL=1)
endif()
if(NOT QWR_PORTABLE)
  # qwr_libxsmm: libxsmm's BLAS fallbacks go to libxsmm's stubs, or to OpenBLAS with the peers
  target_link_libraries(gemm_backend_benchmark PRIVATE qwr_libxsmm)
  target_compile_definitions(gemm_backend_benchmark PRIVATE QWR_BENCH_HAVE_LIBXSMM=1)
endif()

# the libtorch peer (issue 8): its benchmarks join the critic_step_benchmark binary, registered
# from their own translation unit (BM_CriticStep/libtorch/<Env>, ...)
if(QWR_BENCH_PEERS AND TARGET critic_step_benchmark)
  # Debian's libtorch-dev installs TorchConfig.cmake under /usr/lib/<triplet>/cmake/Torch
  find_package(Torch CONFIG)
  if(NOT Torch_FOUND)
    message(FATAL_ERROR "QWR_BENCH_PEERS: libtorch (TorchConfig.cmake) not found: "
                        ${_qwr_peers_hint})
  endif()
  message(STATUS "libtorch benchmark peer: Torch ${Torch_VERSION} from ${Torch_DIR}")
  target_sources(critic_step_benchmark PRIVATE peers/libtorch_critic_step.cc)
  target_link_libraries(critic_step_benchmark PRIVATE ${TORCH_LIBRARIES})
endif()
