add_executable(qwr main.cc commands.cc)
target_link_libraries(qwr PRIVATE qwr_core CLI11::CLI11)
