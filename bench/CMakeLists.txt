# Google Benchmark microbenchmarks; each *_benchmark.cc is its own binary, owned by its issue.
set(_qwr_bench_libs_env_step qwr_envs_mujoco qwr_envs_minatar qwr_envs_toy)
set(_qwr_bench_libs_critic_step qwr_algorithms)
foreach(name env_step critic_step)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${name}_benchmark.cc)
    add_executable(${name}_benchmark ${name}_benchmark.cc)
    target_link_libraries(${name}_benchmark PRIVATE benchmark::benchmark ${_qwr_bench_libs_${name}})
  endif()
endforeach()

# the libtorch peer (issue 8): its benchmarks join the critic_step_benchmark binary, registered
# from their own translation unit (BM_CriticStep/libtorch/<Env>, ...)
if(QWR_BENCH_LIBTORCH AND TARGET critic_step_benchmark)
  # Debian's libtorch-dev installs TorchConfig.cmake under /usr/lib/<triplet>/cmake/Torch
  find_package(Torch REQUIRED CONFIG)
  message(STATUS "libtorch benchmark peer: Torch ${Torch_VERSION} from ${Torch_DIR}")
  target_sources(critic_step_benchmark PRIVATE peers/libtorch_critic_step.cc)
  target_link_libraries(critic_step_benchmark PRIVATE ${TORCH_LIBRARIES})
endif()
