// How the experiment loop drives an agent, declared like the agents' own settings: the switches
// between our loop and the references' (trax at c0beb392, xbpeng/awr). They are set with
// `--set` and in presets and sweeps like any algorithm parameter, are part of the run id when
// they differ from their defaults, and are read by harness/experiment.cc, not by the agents.
#ifndef QWR_ALGORITHMS_LOOP_SETTINGS_H_
#define QWR_ALGORITHMS_LOOP_SETTINGS_H_

#include <string>

#include "core/params.h"

namespace qwr::algorithms {

// How an iteration collects its env steps.
enum class Collect {
  kSteps,     // exactly steps_per_iteration; an open episode continues in the next iteration
  kEpisodes,  // whole episodes until at least steps_per_iteration (trax task.py:487-493,
              // xbpeng rl_agent.py:276-289)
};

struct LoopSettings {
  // clip each action to the box before the env; false passes the raw Gaussian sample, as trax
  // (training.py:376, task.py:232) and xbpeng (rl_agent.py:321-341) do: the env charges its
  // control cost on the raw action and MuJoCo clamps ctrl to ctrlrange itself
  bool clip_actions = false;
  Collect collect = Collect::kSteps;
  // store time-limit truncations as terminal steps (value 0), as trax's `dones` mask every
  // episode end alike (advantages.py:117-119); false bootstraps them from the final observation
  bool truncation_as_terminal = false;
};

// Every key is OmitDefault(): the defaults add nothing to the canonical settings text.
const core::ParamSpec<LoopSettings>& LoopSpec();

// The loop's keys of canonical settings text (other keys are the agent's and are ignored).
LoopSettings LoopOf(const core::Overrides& settings);

}  // namespace qwr::algorithms

#endif  // QWR_ALGORITHMS_LOOP_SETTINGS_H_
