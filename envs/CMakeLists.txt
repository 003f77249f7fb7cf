# qwr_envs: the interface; one library per suite; qwr_envs_all: the registry over all of them
add_library(qwr_envs env.cc)
target_include_directories(qwr_envs PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(qwr_envs PUBLIC qwr_core)

add_subdirectory(mujoco)
add_subdirectory(minatar)
add_subdirectory(toy)
add_library(qwr_envs_all registry.cc)
target_link_libraries(qwr_envs_all PUBLIC qwr_envs qwr_envs_mujoco qwr_envs_minatar qwr_envs_toy)
