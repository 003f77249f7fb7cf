# qwr_envs_minatar: the five MinAtar games
add_library(qwr_envs_minatar minatar_env.cc asterix.cc breakout.cc freeway.cc seaquest.cc
            space_invaders.cc)
target_link_libraries(qwr_envs_minatar PUBLIC qwr_envs)
