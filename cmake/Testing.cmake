# qwr_test(<name> SOURCES <files...> LIBS <targets...>): one Catch2 executable whose test cases
# ctest lists one by one.
function(qwr_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE qwr_catch_main ${T_LIBS})
  target_compile_definitions(${name} PRIVATE QWR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             QWR_BINARY_DIR="${PROJECT_BINARY_DIR}")
  catch_discover_tests(${name} TEST_PREFIX "${name}: " PROPERTIES TIMEOUT 600)
endfunction()
