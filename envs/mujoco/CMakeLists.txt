# qwr_envs_mujoco: the MuJoCo locomotion environments; the models in models/ are found at run
# time in the data folder (core/data.h, cmake/Data.cmake).
add_library(qwr_envs_mujoco mujoco_env.cc halfcheetah.cc hopper.cc walker2d.cc humanoid.cc)
target_link_libraries(qwr_envs_mujoco PUBLIC qwr_envs mujoco::mujoco)
