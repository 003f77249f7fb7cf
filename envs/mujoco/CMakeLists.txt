# qwr_envs_mujoco: the MuJoCo locomotion environments; models are found at run time in
# $QWR_MODELS_DIR, else in this source folder's models/ (baked in below).
add_library(qwr_envs_mujoco mujoco_env.cc halfcheetah.cc hopper.cc walker2d.cc humanoid.cc)
target_link_libraries(qwr_envs_mujoco PUBLIC qwr_envs mujoco::mujoco)
target_compile_definitions(qwr_envs_mujoco
                           PRIVATE QWR_MUJOCO_MODELS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/models")
