include(${PROJECT_SOURCE_DIR}/cmake/Testing.cmake)
add_library(qwr_catch_main STATIC catch_main.cc)
target_link_libraries(qwr_catch_main PUBLIC Catch2::Catch2 qwr_flags)

# one subfolder per source folder, each with its own CMakeLists.txt
foreach(dir core algorithms envs db reports harness sweeps claims results fuzz build)
  add_subdirectory(${dir})
endforeach()
