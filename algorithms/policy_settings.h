// Actor parameterization shared by QWR and AWR: the Gaussian's standard deviation and the
// policy network's architecture (an MLP, or random Fourier features for a policy that can
// memorize individual states: the state-determines-action experiment).
#ifndef QWR_ALGORITHMS_POLICY_SETTINGS_H_
#define QWR_ALGORITHMS_POLICY_SETTINGS_H_

#include <string>
#include <utility>
#include <vector>

#include "core/params.h"

namespace qwr::algorithms {

// kTable is AWR's memorizing policy (algorithms/awr/table_policy.h), declared by AWR only
enum class PolicyArch { kMlp, kFourier, kTable };

struct PolicySettings {
  std::vector<int> hidden = {256, 256};  // MLP hidden layers (kMlp)
  double std = 0.4;                      // Gaussian std (fixed, or the initial value if learned)
  bool learned_std = false;              // a state-independent learned log-std vector
  PolicyArch arch = PolicyArch::kMlp;    // mlp, or fourier: cos(W x + b) features + linear head
  int fourier_features = 1024;           // number of random Fourier features
  double fourier_bandwidth = 10.0;       // std of W: large memorizes states, small is smooth
  // the Gaussian lives in box-normalized units (a - mid) / half-range: xbpeng's action
  // normalizer (rl_agent.py:214-228), so std and the bound penalty are in those units
  bool normalize_actions = false;
};

// The policy parameters every agent's settings struct S declares under the same names
// (policy_std, learned_std, policy_arch, fourier_features, fourier_bandwidth); `table` adds
// policy_arch = table (an agent that implements it).
template <typename S>
void DeclarePolicyParams(core::ParamSpec<S>& spec, bool table = false) {
  std::vector<std::pair<std::string, PolicyArch>> archs = {{"mlp", PolicyArch::kMlp},
                                                           {"fourier", PolicyArch::kFourier}};
  if (table) archs.emplace_back("table", PolicyArch::kTable);
  spec.Double("policy_std", &S::policy_std, 1e-3, 10, "Gaussian policy std (initial if learned)")
      .Bool("learned_std", &S::learned_std, "learn a state-independent log-std vector")
      .Enum("policy_arch", &S::policy_arch, std::move(archs),
            table ? "policy: MLP, random Fourier features with a linear head, or a table over the "
                    "buffer's distinct observations fitted exactly (discrete actions; memorizes)"
                  : "policy network: MLP, or random Fourier features with a linear head")
      .Int("fourier_features", &S::fourier_features, 1, 1 << 16, "random Fourier features")
      .Double("fourier_bandwidth", &S::fourier_bandwidth, 0, 1e6,
              "std of the Fourier projection (on normalized observations)")
      .Bool("normalize_actions", &S::normalize_actions,
            "Gaussian in box-normalized action units (a - mid) / half-range (xbpeng)")
      .OmitDefault();
}

// How observations are normalized before the networks (ObsNormalizer in actor.h).
enum class ObsNorm {
  kAuto,     // running for vector observations, none for images (MinAtar's raw 0/1 frames)
  kRunning,  // running mean/std over the first samples, then frozen
  kNone,     // the raw observation
};

struct ObsNormSettings {
  ObsNorm mode = ObsNorm::kAuto;
  double clip = 10;         // normalized inputs are clipped to [-clip, clip] (0: no clip)
  double std_floor = 0.01;  // the std is at least this (xbpeng util/normalizer.py:129)
  int samples = 300000;     // observations fed to the running statistics, then frozen
};

// The normalizer parameters every agent's settings struct S declares under the same names
// (obs_normalizer, obs_clip, obs_std_floor; normalizer_samples is declared by each agent).
template <typename S>
void DeclareObsNormParams(core::ParamSpec<S>& spec) {
  spec.Enum("obs_normalizer", &S::obs_normalizer,
            {{"auto", ObsNorm::kAuto}, {"running", ObsNorm::kRunning}, {"none", ObsNorm::kNone}},
            "observation normalizer: auto = running for vectors, none for images (MinAtar)")
      .OmitDefault()
      .Double("obs_clip", &S::obs_clip, 0, 1e12,
              "clip of the normalized observations to [-obs_clip, obs_clip] (0: no clip)")
      .OmitDefault()
      .Double("obs_std_floor", &S::obs_std_floor, 0, 1e6,
              "lower bound of the normalizer's std (xbpeng: 0.01)")
      .OmitDefault();
}

template <typename S>
ObsNormSettings ObsNormOf(const S& s) {
  return {s.obs_normalizer, s.obs_clip, s.obs_std_floor, s.normalizer_samples};
}

template <typename S>
PolicySettings PolicyOf(const S& s) {
  return {s.hidden,           s.policy_std,        s.learned_std,      s.policy_arch,
          s.fourier_features, s.fourier_bandwidth, s.normalize_actions};
}

}  // namespace qwr::algorithms

#endif  // QWR_ALGORITHMS_POLICY_SETTINGS_H_
