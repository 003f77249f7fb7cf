add_executable(qwr main.cc commands.cc)
target_link_libraries(qwr PRIVATE qwr_harness qwr_db qwr_envs_all CLI11::CLI11)
