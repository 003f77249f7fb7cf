add_library(qwr_harness experiment.cc progress.cc cost.cc status.cc checkpoint.cc restore.cc run.cc
                        run_lease.cc run_start.cc training.cc verify.cc)
target_include_directories(qwr_harness PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(qwr_harness PUBLIC qwr_core qwr_envs qwr_algorithms qwr_envs_all qwr_db)
