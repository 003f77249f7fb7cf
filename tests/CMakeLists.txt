include(${PROJECT_SOURCE_DIR}/cmake/Testing.cmake)
add_library(qwr_catch_main STATIC catch_main.cc)
target_link_libraries(qwr_catch_main PUBLIC Catch2::Catch2 qwr_flags)
# Catch2's own implementation (the test runner, not code under test) at -O1: at -O3 it is the
# slowest file of a clean build
target_compile_options(qwr_catch_main PRIVATE -O1)

# one subfolder per source folder, each with its own CMakeLists.txt
foreach(dir core algorithms envs db reports harness sweeps render claims results fuzz build structure
            adversarial)
  add_subdirectory(${dir})
endforeach()

# what scripts/test.sh's sanitizer build builds: the executables marked SANITIZER
# (cmake/Testing.cmake), the fuzz targets and the qwr binary that the acceptance tests spawn
get_property(_qwr_sanitizer_targets GLOBAL PROPERTY QWR_SANITIZER_TARGETS)
add_custom_target(sanitizer_tests)
add_dependencies(sanitizer_tests qwr ${_qwr_sanitizer_targets})
