#include "algorithms/loop_settings.h"

namespace qwr::algorithms {

const core::ParamSpec<LoopSettings>& LoopSpec() {
  static const auto* spec = [] {
    using S = LoopSettings;
    auto* s = new core::ParamSpec<S>("the experiment loop");
    s->Bool("clip_actions", &S::clip_actions,
            "clip actions to the box before the env (false: the raw sample, as trax and xbpeng)")
        .OmitDefault()
        .Enum("collect", &S::collect,
              {{"steps", Collect::kSteps}, {"episodes", Collect::kEpisodes}},
              "an iteration collects exactly steps_per_iteration steps, or whole episodes until "
              "at least that many (trax, xbpeng)")
        .OmitDefault()
        .Bool("truncation_as_terminal", &S::truncation_as_terminal,
              "treat time-limit truncations as terminal (trax); false bootstraps them")
        .OmitDefault();
    return s;
  }();
  return *spec;
}

LoopSettings LoopOf(const core::Overrides& settings) {
  LoopSettings loop;
  for (const auto& [key, value] : settings) {
    if (LoopSpec().Has(key)) LoopSpec().Set(loop, key, value);
  }
  return loop;
}

}  // namespace qwr::algorithms
