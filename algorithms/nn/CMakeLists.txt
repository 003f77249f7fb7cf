# qwr_nn: Eigen layers, the QWR Q network, the policy network, optimizers, distributions and the
# observation normalizer
add_library(qwr_nn activation.cc conv2d.cc dense.cc distributions.cc layer_norm.cc mlp.cc
                   normalizer.cc optimizers.cc policy_network.cc q_network.cc tensor.cc)
target_include_directories(qwr_nn PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(qwr_nn PUBLIC qwr_core Eigen3::Eigen)
