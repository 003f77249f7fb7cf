cmake_minimum_required(VERSION 3.22)
project(qwr VERSION 0.1.0 LANGUAGES CXX)

option(QWR_BUILD_TESTS "Build the Catch2 tests" ON)
option(QWR_BUILD_BENCH "Build the Google Benchmark microbenchmarks" ON)
option(QWR_NATIVE "Compile for this CPU (-march=native); results reproducible only on the same CPU" OFF)
option(QWR_PORTABLE "Matrix products with Eigen only: the same bits on every machine of one ISA (the default build uses libxsmm, whose kernels the CPU chooses)" OFF)
option(QWR_WERROR "Treat compiler warnings as errors (on in CI)" OFF)
# the only switch for the benchmark peers: nothing is built against them because CMake finds them
option(QWR_BENCH_PEERS "Build the benchmark peers: OpenBLAS, BLIS and oneDNN in gemm_backend_benchmark, libtorch in critic_step_benchmark (needs scripts/setup.sh --bench-peers)" OFF)
if(DEFINED QWR_BENCH_LIBTORCH)
  message(FATAL_ERROR "QWR_BENCH_LIBTORCH is gone: configure with -DQWR_BENCH_PEERS=ON (all the "
                      "benchmark peers, libtorch included), after deleting QWR_BENCH_LIBTORCH "
                      "from the cache (-UQWR_BENCH_LIBTORCH)")
endif()

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

include(cmake/CompilerFlags.cmake)
include(cmake/Dependencies.cmake)
include(cmake/Provenance.cmake)

# libraries, ground floor first (docs/architecture.md gives the dependency direction)
add_subdirectory(core)
add_subdirectory(algorithms)
add_subdirectory(envs)
add_subdirectory(db)
add_subdirectory(harness)
add_subdirectory(sweeps)
add_subdirectory(reports)
add_subdirectory(harness/app)
include(cmake/Data.cmake)

if(QWR_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(QWR_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# a unity build (CMAKE_UNITY_BUILD=ON: scripts/test.sh's sanitizer build) compiles each target's
# sources in batches, except in the targets whose sources give file-local constants the same names
foreach(_qwr_t qwr_envs_minatar qwr_reports reports_tests)
  if(TARGET ${_qwr_t})
    set_target_properties(${_qwr_t} PROPERTIES UNITY_BUILD OFF)
  endif()
endforeach()

# what this configuration builds beyond the libraries and the qwr binary: only what was asked for
set(_qwr_fuzz OFF)
if(QWR_FUZZ)
  set(_qwr_fuzz ON)
endif()
message(STATUS "qwr optional parts (each on only when its option asks for it):")
message(STATUS "  tests            ${QWR_BUILD_TESTS}  (QWR_BUILD_TESTS)")
message(STATUS "  benchmarks       ${QWR_BUILD_BENCH}  (QWR_BUILD_BENCH)")
message(STATUS "  benchmark peers  ${QWR_BENCH_PEERS}  (QWR_BENCH_PEERS: OpenBLAS, BLIS, oneDNN, libtorch)")
message(STATUS "  fuzz targets     ${_qwr_fuzz}  (QWR_FUZZ)")
message(STATUS "  portable GEMM    ${QWR_PORTABLE}  (QWR_PORTABLE: Eigen instead of libxsmm)")
