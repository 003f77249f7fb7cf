foreach(dir mujoco minatar toy)
  add_subdirectory(${dir})
endforeach()
qwr_test(envs_conformance_tests SOURCES conformance_test.cc options_test.cc LIBS qwr_envs_all)
