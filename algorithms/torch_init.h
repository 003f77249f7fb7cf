// PyTorch's weight initializations, for the agents that follow CleanRL (SAC, PPO): nn.Linear's
// default and torch.nn.init.orthogonal_. Draws come from core::Rng in double, row by row of W
// then the bias, so a seed gives the same network everywhere (not PyTorch's numbers).
#ifndef QWR_ALGORITHMS_TORCH_INIT_H_
#define QWR_ALGORITHMS_TORCH_INIT_H_

#include "algorithms/nn/dense.h"
#include "algorithms/nn/mlp.h"
#include "core/rng.h"

namespace qwr::algorithms {

// nn.Linear.reset_parameters: W ~ U(±1/sqrt(fan_in)) (kaiming_uniform with a = sqrt(5)) and
// b ~ U(±1/sqrt(fan_in)).
void TorchDefaultInit(nn::Dense<float>& layer, core::Rng& rng);
void TorchDefaultInit(nn::Mlp<float>& mlp, core::Rng& rng);

// torch.nn.init.orthogonal_(W, gain) and b = bias: Q of the QR decomposition of a standard
// normal matrix (the larger side first), signs fixed by diag(R), times `gain`. For out ≤ in the
// rows of W are orthonormal · gain, otherwise its columns.
void OrthogonalInit(nn::Dense<float>& layer, double gain, double bias, core::Rng& rng);

}  // namespace qwr::algorithms

#endif  // QWR_ALGORITHMS_TORCH_INIT_H_
