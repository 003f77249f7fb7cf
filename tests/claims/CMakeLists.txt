qwr_test(claims_tests SOURCES agent_conformance_test.cc claims_test.cc fidelity_test.cc regression_test.cc LIBS
         qwr_harness qwr_envs_all
             qwr_db)
