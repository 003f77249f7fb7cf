# Third-party packages, all from Debian (scripts/setup.sh installs them).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(mujoco 2.2 REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(fmt 9 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(tomlplusplus REQUIRED IMPORTED_TARGET tomlplusplus)
if(QWR_BUILD_TESTS)
  find_package(Catch2 2 REQUIRED)
  include(Catch)
endif()
if(QWR_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()
set(QWR_MUJOCO_VERSION "${mujoco_VERSION}")

# the GEMM backend of the networks (algorithms/nn/gemm.h): libxsmm by default, Eigen alone with
# QWR_PORTABLE=ON
if(NOT QWR_PORTABLE)
  pkg_check_modules(libxsmm IMPORTED_TARGET libxsmm)
  find_library(QWR_XSMMNOBLAS_LIB xsmmnoblas)
  if(NOT libxsmm_FOUND OR NOT QWR_XSMMNOBLAS_LIB)
    message(FATAL_ERROR "libxsmm not found: run scripts/setup.sh (it installs libxsmm-dev), or "
                        "configure with -DQWR_PORTABLE=ON for the Eigen-only build")
  endif()
  message(STATUS "GEMM backend: libxsmm ${libxsmm_VERSION}")
  # qwr_libxsmm, what every binary links for libxsmm. Its BLAS fallbacks (sgemm_, dgemm_,
  # sgemv_, dgemv_) are never called (MatMul uses its JIT kernels or Eigen): by default they
  # resolve to libxsmm's stubs, libxsmmnoblas.a, which must come after libxsmm.a on the link
  # line (pkg-config's "-lxsmmnoblas -lxsmm" is the wrong order), so both go in one group the
  # linker rescans. With the benchmark peers a real BLAS links instead: the stubs would take
  # the place of its sgemm_.
  add_library(qwr_libxsmm INTERFACE)
  if(QWR_BENCH_PEERS)
    find_package(BLAS REQUIRED)
    target_link_libraries(qwr_libxsmm INTERFACE PkgConfig::libxsmm BLAS::BLAS)
  else()
    # the archive itself (a group takes libraries, not pkg-config's interface target), then
    # the system libraries pkg-config lists after it
    if(CMAKE_VERSION VERSION_LESS 3.24)
      message(FATAL_ERROR "CMake ${CMAKE_VERSION} has no $<LINK_GROUP> (3.24+; Debian 12 has "
                          "3.25): the libxsmm build needs it, or configure with -DQWR_PORTABLE=ON")
    endif()
    find_library(QWR_XSMM_LIB NAMES libxsmm.a xsmm HINTS ${libxsmm_LIBRARY_DIRS} NO_DEFAULT_PATH)
    find_library(QWR_XSMM_LIB NAMES libxsmm.a xsmm)
    find_package(Threads REQUIRED)
    target_include_directories(qwr_libxsmm INTERFACE ${libxsmm_INCLUDE_DIRS})
    target_link_libraries(
      qwr_libxsmm INTERFACE "$<LINK_GROUP:RESCAN,${QWR_XSMM_LIB},${QWR_XSMMNOBLAS_LIB}>"
                            Threads::Threads ${CMAKE_DL_LIBS} rt m)
  endif()
else()
  message(STATUS "GEMM backend: Eigen (QWR_PORTABLE=ON)")
endif()
