qwr_test(envs_mujoco_tests
         SOURCES models_test.cc rewards_test.cc
         LIBS qwr_envs_mujoco)
