# qwr_nn: networks; qwr_replay: the buffer and TD(lambda); qwr_algorithms: agents + registry
add_subdirectory(nn)
add_subdirectory(replay)

add_library(qwr_algorithms registry.cc loop_settings.cc actor.cc weight_stats.cc
                           random/random_agent.cc qwr/settings.cc
                           qwr/qwr_agent.cc awr/settings.cc awr/awr_agent.cc awr/table_policy.cc
                           torch_init.cc sac/settings.cc sac/sac_agent.cc
                           ppo/settings.cc ppo/ppo_agent.cc)
target_include_directories(qwr_algorithms PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(qwr_algorithms PUBLIC qwr_core qwr_replay qwr_nn)
# Theorem 2 of the QWR paper on the enumerated chain, computed for `qwr report`
target_sources(qwr_algorithms PRIVATE qwr/theorem2.cc)
