add_executable(qwr main.cc commands.cc commands_sweep.cc commands_report.cc)
target_link_libraries(qwr PRIVATE qwr_harness qwr_db qwr_envs_all qwr_sweeps qwr_reports
                                  CLI11::CLI11)
