#include "algorithms/awr/awr_agent.h"

#include <algorithm>
#include <cmath>

#include "core/hash.h"
#include "core/interrupt.h"

namespace qwr::algorithms::awr {

// --- ValueNetwork

ValueNetwork::ValueNetwork(const nn::BodySpec& body, core::Rng& rng)
    : body_(body), head_(body_.out_size(), 1) {
  body_.Init(nn::InitScheme::kGlorotUniform, rng);
  head_.Init(nn::InitScheme::kGlorotUniform, rng);
}

const Matf& ValueNetwork::Forward(const Eigen::Ref<const Matf>& obs) {
  return head_.Forward(body_.Forward(obs));
}

void ValueNetwork::Backward(const Eigen::Ref<const Matf>& obs, const Eigen::Ref<const Matf>& dv) {
  const Matf& dfeatures = head_.Backward(body_.Forward(obs), dv, /*need_dx=*/true);
  body_.Backward(obs, dfeatures);
}

nn::ParamList<float> ValueNetwork::Params() {
  nn::ParamList<float> params;
  body_.AppendParams(params);
  head_.AppendParams(params);
  return params;
}

// --- AwrAgent

AwrAgent::AwrAgent(const AwrSettings& settings, const core::Spaces& spaces, uint64_t seed)
    : s_(settings),
      spaces_(spaces),
      scale_(1.0 / (1.0 - settings.gamma)),
      init_rng_(core::Rng::Derive(seed, "init")),
      rng_(core::Rng::Derive(seed, "agent")),
      normalizer_(spaces, ObsNormOf(settings)),
      actor_(PolicyOf(settings), spaces, init_rng_),
      critic_(MakeBody(spaces.obs_shape, settings.hidden), init_rng_) {
  nn::ConfigureEigenForReproducibility();
  if (s_.optimizer == awr::Optimizer::kAdam) {
    actor_opt_ = algorithms::Optimizer::Adam(actor_.Params(), s_.actor_lr, s_.grad_clip);
    critic_opt_ = algorithms::Optimizer::Adam(critic_.Params(), s_.critic_lr, s_.grad_clip);
  } else {
    actor_opt_ =
        algorithms::Optimizer::Sgd(actor_.Params(), s_.actor_lr, s_.momentum, s_.grad_clip);
    critic_opt_ =
        algorithms::Optimizer::Sgd(critic_.Params(), s_.critic_lr, s_.momentum, s_.grad_clip);
  }
  const int b = s_.batch_size;
  rows_.resize(b);
  obs_.resize(spaces.obs_size(), b);
  actions_.resize(actor_.action_rows(), b);
  coeffs_.resize(1, b);
  dv_.resize(1, b);
  act_obs_.resize(spaces.obs_size(), 1);
}

DataSchedule AwrAgent::schedule() const {
  return {s_.steps_per_iteration, {replay::Capacity::Kind::kSteps, s_.replay_steps}};
}

void AwrAgent::Act(std::span<const double> obs, ActMode mode, std::span<double> action,
                   std::span<float> dist_params) {
  normalizer_.One(obs, act_obs_);
  actor_.Act(act_obs_, mode, rng_, action, dist_params);
}

int AwrAgent::ScaledSteps(int steps, int64_t new_samples) const {
  if (!s_.scale_steps_with_data) return steps;
  // the reference code scales the step counts with the new data: ceil(steps · new / 2048)
  return static_cast<int>(std::ceil(double(steps) * double(new_samples) / 2048.0));
}

void AwrAgent::ComputeValues(const replay::ReplayBuffer& buffer) {
  const int64_t n = buffer.size();
  values_.assign(n, 0.0);
  constexpr int64_t kChunk = 1024;
  std::vector<int64_t> rows;
  Matf obs;
  for (int64_t begin = 0; begin < n; begin += kChunk) {
    const int64_t end = std::min(n, begin + kChunk);
    rows.resize(end - begin);
    for (int64_t r = begin; r < end; ++r) rows[r - begin] = r;
    obs.resize(spaces_.obs_size(), end - begin);
    normalizer_.Batch(buffer, rows, obs);
    const Matf& v = critic_.Forward(obs);
    for (int64_t r = begin; r < end; ++r) values_[r] = v(0, r - begin) * scale_;
  }
  tail_value_ = 0;
  if (buffer.has_open_tail()) {
    Matf tail(spaces_.obs_size(), 1);
    std::vector<double> raw(buffer.open_tail(), buffer.open_tail() + spaces_.obs_size());
    normalizer_.One(raw, tail);
    tail_value_ = critic_.Forward(tail)(0, 0) * scale_;
  }
}

void AwrAgent::ComputeReturns(const replay::ReplayBuffer& buffer) {
  ComputeValues(buffer);
  const int64_t n = buffer.size();
  returns_.assign(n, 0.0);
  const double gamma = s_.gamma, lambda = s_.td_lambda;
  for (int64_t r = n - 1; r >= 0; --r) {
    if (!buffer.has_action(r)) {
      returns_[r] = values_[r];  // a final row: bootstrap V(s_last)
      continue;
    }
    double next_v = tail_value_, next_r = tail_value_;
    if (buffer.has_next_row(r)) next_v = values_[r + 1], next_r = returns_[r + 1];
    const double bootstrap = buffer.terminated(r) ? 0.0 : (1 - lambda) * next_v + lambda * next_r;
    returns_[r] = buffer.reward(r) + gamma * bootstrap;
  }
}

double AwrAgent::ActorStepOn(const replay::ReplayBuffer& buffer, std::span<const int64_t> rows,
                             std::span<const double> normalized_advantages) {
  const int b = static_cast<int>(rows.size());
  Matf obs(spaces_.obs_size(), b), actions(actor_.action_rows(), b), coeffs(1, b);
  normalizer_.Batch(buffer, rows, obs);
  for (int i = 0; i < b; ++i) {
    for (int d = 0; d < actions.rows(); ++d) actions(d, i) = buffer.action(rows[i])[d];
    // w = min(exp(adv / β), weight_clip); the loss is -mean(w log π(a|s)) on buffer actions
    coeffs(0, i) =
        static_cast<float>(std::min(std::exp(normalized_advantages[i] / s_.beta), s_.weight_clip));
  }
  return actor_.Step(obs, actions, /*n=*/1, coeffs, actor_opt_, s_.action_bound_penalty);
}

IterationStats AwrAgent::Train(replay::ReplayBuffer& buffer, int iteration) {
  normalizer_.Update(buffer);
  int64_t new_samples = 0;
  for (int64_t r = buffer.first_row_of_iteration(); r < buffer.size(); ++r) {
    new_samples += buffer.has_action(r);
  }
  const int b = s_.batch_size;
  const float inv_scale = static_cast<float>(1.0 / scale_);

  // critic: regression on returns computed once with the current V and held fixed
  ComputeReturns(buffer);
  double critic_loss = 0, mean_target = 0;
  const int critic_steps = ScaledSteps(s_.critic_steps, new_samples);
  for (int step = 0; step < critic_steps; ++step) {
    core::ThrowIfStopRequested();
    for (int i = 0; i < b; ++i) rows_[i] = buffer.SampleStart(rng_, 1);
    normalizer_.Batch(buffer, rows_, obs_);
    const Matf& v = critic_.Forward(obs_);
    double loss = 0;
    for (int i = 0; i < b; ++i) {
      // 0.5 · mean((norm(R) - norm(V))²) with the fixed normalizer std 1/(1-γ)
      const float err = v(0, i) - static_cast<float>(returns_[rows_[i]]) * inv_scale;
      loss += 0.5 * double(err) * err;
      dv_(0, i) = err / float(b);
      mean_target += returns_[rows_[i]] / (double(b) * critic_steps);
    }
    critic_.Backward(obs_, dv_);
    critic_opt_.Step();
    critic_loss += loss / b;
  }

  // advantages with the new V, normalized once over the whole buffer
  ComputeReturns(buffer);
  advantages_.assign(buffer.size(), 0.0);
  double sum = 0, sq = 0, count = 0, mean_v = 0;
  for (int64_t r = 0; r < buffer.size(); ++r) {
    if (!buffer.has_action(r)) continue;
    const double adv = returns_[r] - values_[r];
    advantages_[r] = adv;
    sum += adv, sq += adv * adv, count += 1, mean_v += values_[r];
  }
  const double mean = sum / std::max(1.0, count);
  const double std = std::sqrt(std::max(0.0, sq / std::max(1.0, count) - mean * mean));
  for (double& a : advantages_) a = (a - mean) / (std + 1e-5);

  // actor: weighted maximum likelihood of the buffer actions
  double actor_loss = 0, w_sum = 0, w_top = 0, clipped = 0;
  const int actor_steps = ScaledSteps(s_.actor_steps, new_samples);
  std::vector<double> adv(b);
  for (int step = 0; step < actor_steps; ++step) {
    core::ThrowIfStopRequested();
    for (int i = 0; i < b; ++i) {
      rows_[i] = buffer.SampleStart(rng_, 1);
      adv[i] = advantages_[rows_[i]];
      const double w = std::exp(adv[i] / s_.beta);
      w_sum += std::min(w, s_.weight_clip);
      w_top = std::max(w_top, std::min(w, s_.weight_clip));
      clipped += w > s_.weight_clip;
    }
    actor_loss += ActorStepOn(buffer, rows_, adv);
  }
  const double na = std::max(1, actor_steps) * double(b);

  IterationStats stats = {{"critic_loss", critic_loss / std::max(1, critic_steps)},
                          {"actor_loss", actor_loss / std::max(1, actor_steps)},
                          {"mean_q", mean_v / std::max(1.0, count)},
                          {"mean_target", mean_target},
                          {"advantage_std", std},
                          {"weight_mean", w_sum / na},
                          {"weight_max", w_top},
                          {"weight_clipped_fraction", clipped / na},
                          {"replay_steps", static_cast<double>(buffer.num_steps())}};
  normalizer_.TakeStats(stats);
  AppendFitStats(stats, buffer, normalizer_, actor_);
  return stats;
}

void AwrAgent::Save(core::Writer& out) const {
  out.Tag("awr_agent");
  rng_.Save(out);
  normalizer_.Save(out);
  actor_.Save(out);
  nn::SaveParams(out, critic_.Params());
  actor_opt_.Save(out);
  critic_opt_.Save(out);
}

void AwrAgent::Load(core::Reader& in) {
  in.Tag("awr_agent");
  rng_.Load(in);
  normalizer_.Load(in);
  actor_.Load(in);
  nn::LoadParams(in, critic_.Params());
  actor_opt_.Load(in);
  critic_opt_.Load(in);
}

uint64_t AwrAgent::ParameterHash() const {
  return core::Hasher().Add(actor_.ParameterHash()).Add(nn::HashParams(critic_.Params())).Digest();
}

bool AwrAgent::ParametersFinite() const {
  return actor_.ParametersFinite() && nn::ParamsFinite(critic_.Params());
}

}  // namespace qwr::algorithms::awr
