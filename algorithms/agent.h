// The agent interface. Agents see only spaces (core/spaces.h) and the replay buffer; the
// experiment loop (harness/) wires them to environments.
#ifndef QWR_ALGORITHMS_AGENT_H_
#define QWR_ALGORITHMS_AGENT_H_

#include <span>
#include <string>
#include <utility>
#include <vector>

#include "algorithms/replay/replay_buffer.h"
#include "core/serialize.h"
#include "core/spaces.h"

namespace qwr::algorithms {

enum class ActMode {
  kExplore,        // sample from the acting distribution (training collection)
  kDeterministic,  // its mode: Gaussian mean or argmax (evaluation); consumes no randomness
};

// Named scalars of one training iteration, in a fixed order.
using IterationStats = std::vector<std::pair<std::string, double>>;

// How much data the agent's replay keeps, how many env steps one iteration collects (the
// harness evaluates and records after each), and how often the agent trains during collection.
struct DataSchedule {
  int steps_per_iteration = 1000;
  replay::Capacity capacity;
  // TrainStep runs after every `train_every`-th env step of the run (SAC: 1, PPO: its rollout
  // length); 0: never, the agent learns once per iteration in Train (QWR, AWR)
  int train_every = 0;
};

class Agent {
 public:
  virtual ~Agent() = default;

  // Parameters of the acting distribution stored with every step (μ): Gaussian mean (and
  // log-std if learned) or categorical logits.
  virtual int dist_param_size() const = 0;
  virtual DataSchedule schedule() const = 0;

  // Chooses an action for `obs` and writes the acting distribution's parameters. In
  // kDeterministic mode it writes the mode and consumes no randomness.
  virtual void Act(std::span<const double> obs, ActMode mode, std::span<double> action,
                   std::span<float> dist_params) = 0;

  // One iteration of training on the buffer (which holds this iteration's new data); an agent
  // with a train cadence learns in TrainStep and reports the iteration's statistics here.
  virtual IterationStats Train(replay::ReplayBuffer& buffer, int iteration) = 0;

  // The training cadence (schedule().train_every > 0): called during collection once the run's
  // env step number `env_steps` (1-based, counted over the whole run) is in the buffer, with the
  // open episode's current observation set as the buffer's open tail.
  virtual void TrainStep(replay::ReplayBuffer& /*buffer*/, int64_t /*env_steps*/) {}

  // Exact state: networks, optimizers, normalizers, random streams.
  virtual void Save(core::Writer& out) const = 0;
  virtual void Load(core::Reader& in) = 0;

  // A 64-bit hash of every parameter, for bit-identity checks.
  virtual uint64_t ParameterHash() const = 0;
  // false once any parameter is NaN or infinite
  virtual bool ParametersFinite() const = 0;
};

}  // namespace qwr::algorithms

#endif  // QWR_ALGORITHMS_AGENT_H_
