# qwr_envs_toy: small deterministic environments (chains, point mass)
add_library(qwr_envs_toy chain.cc point_mass.cc)
target_link_libraries(qwr_envs_toy PUBLIC qwr_envs)
