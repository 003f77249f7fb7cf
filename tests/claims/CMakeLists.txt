qwr_test(claims_tests SOURCES agent_conformance_test.cc claims_test.cc fidelity_test.cc
         sac_ppo_learning_test.cc ALONE regression_test.cc LIBS qwr_harness qwr_envs_all qwr_db
         qwr_reports)
# the demo's chain cells (sweeps/quick.toml) through the sweep plan, TrainRun and the report's
# verdict
qwr_test(degenerate_demo_tests SOURCES degenerate_demo_test.cc LIBS qwr_harness qwr_sweeps
         qwr_reports qwr_db)
