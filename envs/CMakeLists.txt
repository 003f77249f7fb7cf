add_library(qwr_envs env.cc)
target_include_directories(qwr_envs PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(qwr_envs PUBLIC qwr_core)
