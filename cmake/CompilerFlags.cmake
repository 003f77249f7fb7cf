# Compiler flags shared by every target: ISA level, warnings, no fast-math.
add_library(qwr_flags INTERFACE)
if(QWR_NATIVE)
  set(QWR_ISA_FLAGS "-march=native")
else()
  # portable default; pinned so that one binary gives the same bits on every x86-64-v3 machine
  set(QWR_ISA_FLAGS "-march=x86-64-v3")
endif()
separate_arguments(_qwr_isa UNIX_COMMAND "${QWR_ISA_FLAGS}")
target_compile_options(qwr_flags INTERFACE ${_qwr_isa} -fno-fast-math -Wall -Wextra
                                           -Wno-unused-parameter)
# GCC 12 reports false -Wrestrict positives inside std::string at -O3 (GCC bug 105329)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(qwr_flags INTERFACE -Wno-restrict)
  # with -march=native (AVX-512) GCC 12 reports false -Wmaybe-uninitialized inside its own
  # intrinsics headers, inlined through Eigen
  if(QWR_NATIVE)
    target_compile_options(qwr_flags INTERFACE -Wno-maybe-uninitialized)
  endif()
endif()
if(QWR_WERROR)
  target_compile_options(qwr_flags INTERFACE -Werror)
endif()
# math is single-threaded per run: parallelism comes from running cells side by side
target_compile_definitions(qwr_flags INTERFACE EIGEN_DONT_PARALLELIZE EIGEN_MPL2_ONLY)

# the fuzz targets' coverage hooks (QWR_FUZZ, clang): on every object, so that libFuzzer is
# guided through the parsers and loaders it feeds, except in Eigen's and qwr::nn's numeric code
# (tests/fuzz/coverage-ignorelist.txt), where the hooks on every loop made the training in the
# sanitizer build's tests 2.4 times slower and guide no fuzz target. The list's digest is a
# definition, so that a compiler cache misses when the list changes.
if(QWR_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "QWR_FUZZ needs clang (CMAKE_CXX_COMPILER=clang++)")
  endif()
  set(_qwr_ignorelist ${CMAKE_SOURCE_DIR}/tests/fuzz/coverage-ignorelist.txt)
  file(MD5 ${_qwr_ignorelist} _qwr_ignorelist_md5)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_qwr_ignorelist})
  target_compile_options(qwr_flags INTERFACE -fsanitize=fuzzer-no-link
                                             -fsanitize-coverage-ignorelist=${_qwr_ignorelist})
  target_compile_definitions(qwr_flags INTERFACE QWR_COVERAGE_IGNORELIST=${_qwr_ignorelist_md5})
endif()
