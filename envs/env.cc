#include "envs/env.h"

#include <stdexcept>

namespace qwr::envs {

Env::Env(EnvSpec spec) : spec_(std::move(spec)) {
  int size = 1;
  for (int d : spec_.obs_shape) size *= d;
  obs_.assign(size, 0.0);
}

std::span<const double> Env::Reset(uint64_t seed) {
  elapsed_ = 0;
  done_ = false;
  ResetImpl(seed);
  return obs_;
}

StepResult Env::Step(std::span<const double> action) {
  if (done_) throw std::logic_error(spec_.name + ": Step() after the episode ended");
  if (static_cast<int>(action.size()) != spec_.action.size()) {
    throw std::logic_error(spec_.name + ": action of size " + std::to_string(action.size()) +
                           ", expected " + std::to_string(spec_.action.size()));
  }
  const auto [reward, terminated] = StepImpl(action);
  ++elapsed_;
  StepResult result{obs_, reward, terminated, false};
  // a terminal on the last step is a terminal, not a truncation
  result.truncated = !terminated && elapsed_ >= spec_.time_limit;
  done_ = result.terminated || result.truncated;
  return result;
}

void Env::SaveState(core::Writer& out) const {
  out.Tag("env:" + spec_.name);
  out.I64(elapsed_);
  out.U8(done_ ? 1 : 0);
  out.Vec(obs_);
  SaveImpl(out);
}

void Env::LoadState(core::Reader& in) {
  in.Tag("env:" + spec_.name);
  elapsed_ = static_cast<int>(in.I64());
  done_ = in.U8() != 0;
  in.ArrayInto(std::span<double>(obs_));
  LoadImpl(in);
}

}  // namespace qwr::envs
