# qwr_envs_minatar: the five MinAtar games
add_library(qwr_envs_minatar minatar_env.cc asterix.cc breakout.cc freeway.cc seaquest.cc
            space_invaders.cc)
target_link_libraries(qwr_envs_minatar PUBLIC qwr_envs)
# a unity build (scripts/test.sh's sanitizer build) batches the games' sources, except the two
# whose file-local constants keep the names MinAtar gives them in more than one game
set_source_files_properties(seaquest.cc space_invaders.cc PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
