# qwr_test(<name> [SANITIZER] SOURCES <files...> [ALONE <files...>] LIBS <targets...>): one
# Catch2 executable whose test cases ctest lists one by one. SANITIZER: scripts/test.sh's
# sanitizer build runs it too (its tests carry the label `sanitizer`; the target
# `sanitizer_tests` builds every such executable). Its sources compile in unity batches
# (CMAKE_UNITY_BUILD_BATCH_SIZE, 8 by default): each batch parses Catch2 and Eigen and
# instantiates their templates once instead of once per file. ALONE lists sources that must
# compile on their own (one that replaces malloc, one whose file-local names another file also
# uses). Only test code is batched: the libraries under test compile file by file exactly as in
# every other build, so the bits they compute do not depend on it.
function(qwr_test name)
  cmake_parse_arguments(T "SANITIZER" "" "SOURCES;ALONE;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES} ${T_ALONE})
  set_target_properties(${name} PROPERTIES UNITY_BUILD ON)
  if(T_ALONE)
    set_source_files_properties(${T_ALONE} PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
  endif()
  target_link_libraries(${name} PRIVATE qwr_catch_main ${T_LIBS})
  target_compile_definitions(${name} PRIVATE QWR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             QWR_BINARY_DIR="${PROJECT_BINARY_DIR}")
  set(properties TIMEOUT 600)
  if(T_SANITIZER)
    list(APPEND properties LABELS sanitizer)
    set_property(GLOBAL APPEND PROPERTY QWR_SANITIZER_TARGETS ${name})
  endif()
  catch_discover_tests(${name} TEST_PREFIX "${name}: " PROPERTIES ${properties})
endfunction()
