# Google Benchmark microbenchmarks; each *_benchmark.cc is its own binary, owned by its issue.
set(_qwr_bench_libs_env_step qwr_envs_mujoco qwr_envs_minatar qwr_envs_toy)
set(_qwr_bench_libs_critic_step qwr_algorithms)
foreach(name env_step critic_step)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${name}_benchmark.cc)
    add_executable(${name}_benchmark ${name}_benchmark.cc)
    target_link_libraries(${name}_benchmark PRIVATE benchmark::benchmark ${_qwr_bench_libs_${name}})
  endif()
endforeach()
