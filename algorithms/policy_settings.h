// Actor parameterization shared by QWR and AWR: the Gaussian's standard deviation and the
// policy network's architecture (an MLP, or random Fourier features for a policy that can
// memorize individual states: the state-determines-action experiment).
#ifndef QWR_ALGORITHMS_POLICY_SETTINGS_H_
#define QWR_ALGORITHMS_POLICY_SETTINGS_H_

#include <vector>

#include "core/params.h"

namespace qwr::algorithms {

enum class PolicyArch { kMlp, kFourier };

struct PolicySettings {
  std::vector<int> hidden = {256, 256};  // MLP hidden layers (kMlp)
  double std = 0.4;                      // Gaussian std (fixed, or the initial value if learned)
  bool learned_std = false;              // a state-independent learned log-std vector
  PolicyArch arch = PolicyArch::kMlp;    // mlp, or fourier: cos(W x + b) features + linear head
  int fourier_features = 1024;           // number of random Fourier features
  double fourier_bandwidth = 10.0;       // std of W: large memorizes states, small is smooth
};

// The policy parameters every agent's settings struct S declares under the same names
// (policy_std, learned_std, policy_arch, fourier_features, fourier_bandwidth).
template <typename S>
void DeclarePolicyParams(core::ParamSpec<S>& spec) {
  spec.Double("policy_std", &S::policy_std, 1e-3, 10, "Gaussian policy std (initial if learned)")
      .Bool("learned_std", &S::learned_std, "learn a state-independent log-std vector")
      .Enum("policy_arch", &S::policy_arch,
            {{"mlp", PolicyArch::kMlp}, {"fourier", PolicyArch::kFourier}},
            "policy network: MLP, or random Fourier features with a linear head")
      .Int("fourier_features", &S::fourier_features, 1, 1 << 16, "random Fourier features")
      .Double("fourier_bandwidth", &S::fourier_bandwidth, 0, 1e6,
              "std of the Fourier projection (on normalized observations)");
}

template <typename S>
PolicySettings PolicyOf(const S& s) {
  return {s.hidden,      s.policy_std,       s.learned_std,
          s.policy_arch, s.fourier_features, s.fourier_bandwidth};
}

}  // namespace qwr::algorithms

#endif  // QWR_ALGORITHMS_POLICY_SETTINGS_H_
