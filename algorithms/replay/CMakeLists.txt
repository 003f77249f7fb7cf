add_library(qwr_replay replay_buffer.cc)
target_include_directories(qwr_replay PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(qwr_replay PUBLIC qwr_core)
