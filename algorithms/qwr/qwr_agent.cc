#include "algorithms/qwr/qwr_agent.h"

#include <algorithm>
#include <cmath>

#include "algorithms/qwr/aggregate.h"
#include "algorithms/replay/td_lambda.h"
#include "core/hash.h"
#include "core/interrupt.h"

namespace qwr::algorithms::qwr {
namespace {

nn::QNetworkSpec MakeQSpec(const QwrSettings& s, const core::Spaces& spaces) {
  nn::QNetworkSpec spec;
  spec.body = MakeBody(spaces.obs_shape, s.hidden);
  spec.width = s.inject_width > 0 ? s.inject_width : s.hidden.back();
  if (spaces.action.discrete()) {
    spec.num_actions = spaces.action.n;
  } else {
    spec.action_dim = spaces.action.size();
  }
  return spec;
}

}  // namespace

QwrAgent::QwrAgent(const QwrSettings& settings, const core::Spaces& spaces, uint64_t seed)
    : s_(settings),
      spaces_(spaces),
      // trax enumerates the discrete actions when the sample count equals |A|
      enumerate_(spaces.action.discrete() && settings.n_samples == spaces.action.n),
      scale_(settings.scale_value_targets ? 1.0 / (1.0 - settings.gamma) : 1.0),
      init_rng_(core::Rng::Derive(seed, "init")),
      rng_(core::Rng::Derive(seed, "agent")),
      normalizer_(spaces, ObsNormOf(settings)),
      actor_(PolicyOf(settings), spaces, init_rng_),
      critic_(MakeQSpec(settings, spaces)),
      target_(MakeQSpec(settings, spaces)),
      critic_eval_(MakeQSpec(settings, spaces)) {
  nn::ConfigureEigenForReproducibility();
  critic_.Init(init_rng_);
  target_.SetBf16(s_.precision == Precision::kBf16);
  target_.CopyParamsFrom(critic_);
  critic_eval_.CopyParamsFrom(critic_);
  actor_opt_ = Optimizer::Adam(actor_.Params(), s_.actor_lr, s_.grad_clip);
  critic_opt_ = Optimizer::Adam(critic_.Params(), s_.critic_lr, s_.grad_clip);

  const int b = s_.batch_size, t = s_.margin, n = s_.n_samples;
  const int obs = spaces.obs_size(), rows = actor_.action_rows();
  starts_.resize(b);
  lengths_.resize(b);
  next_rows_.resize(b * t);
  obs_.resize(obs, b);
  actions_.resize(rows, b);
  next_obs_.resize(obs, b * t);
  next_actions_.resize(rows, b * t * n);
  next_mu_.resize(1, b * t * n);
  dq_.resize(1, b);
  v_next_.resize(b * t);
  targets_.resize(b);
  actor_rows_.resize(b);
  actor_obs_.resize(obs, b);
  actor_actions_.resize(rows, b * n);
  actor_mu_.resize(1, b * n);
  coeffs_.resize(1, b * n);
  act_obs_.resize(obs, 1);
  q_reward_.resize(n);
  rewards_.resize(t);
  terminated_ = std::make_unique<bool[]>(t);
}

DataSchedule QwrAgent::schedule() const {
  return {s_.steps_per_iteration, {replay::Capacity::Kind::kIterations, s_.n_replay_epochs}};
}

void QwrAgent::Act(std::span<const double> obs, ActMode mode, std::span<double> action,
                   std::span<float> dist_params) {
  normalizer_.One(obs, act_obs_, /*record=*/mode == ActMode::kExplore);
  actor_.Act(act_obs_, mode, rng_, action, dist_params);
}

void QwrAgent::SampleCriticBatch(const replay::ReplayBuffer& buffer) {
  const int b = s_.batch_size, t = s_.margin;
  for (int i = 0; i < b; ++i) {
    const int64_t start = buffer.SampleStart(rng_, t);
    starts_[i] = start;
    lengths_[i] = buffer.SliceLength(start, t);
    // slot k holds s_{k+1}; slots past an episode end repeat the last real next state
    for (int k = 0; k < t; ++k) next_rows_[i * t + k] = start + std::min(k, lengths_[i] - 1) + 1;
  }
  normalizer_.Batch(buffer, starts_, obs_);
  for (int i = 0; i < b; ++i) {
    for (int d = 0; d < actions_.rows(); ++d) actions_(d, i) = buffer.action(starts_[i])[d];
  }
  // with the target cache, V_F of the next states is already known
  if (s_.target_cache) return;
  normalizer_.Batch(buffer, next_rows_, next_obs_);
  actor_.SampleFromStored(buffer, next_rows_, s_.n_samples, enumerate_, rng_, next_actions_,
                          next_mu_);
}

void QwrAgent::RefreshTargetCache(const replay::ReplayBuffer& buffer) {
  const int n = s_.n_samples;
  const int64_t rows = buffer.size();
  v_cache_.resize(rows);
  // fixed-size chunks (the last one padded by repeating its last row): no workspace reshapes
  constexpr int kChunk = 512;
  cache_rows_.resize(kChunk);
  cache_obs_.resize(spaces_.obs_size(), kChunk);
  cache_actions_.resize(actor_.action_rows(), kChunk * n);
  cache_mu_.resize(1, kChunk * n);
  q_reward_.resize(n);
  const float scale = static_cast<float>(scale_);
  for (int64_t begin = 0; begin < rows; begin += kChunk) {
    const int64_t count = std::min<int64_t>(kChunk, rows - begin);
    for (int i = 0; i < kChunk; ++i) cache_rows_[i] = begin + std::min<int64_t>(i, count - 1);
    normalizer_.Batch(buffer, cache_rows_, cache_obs_);
    actor_.SampleFromStored(buffer, cache_rows_, n, enumerate_, rng_, cache_actions_, cache_mu_);
    const Matf& q = target_.Evaluate(cache_obs_, cache_actions_, n);
    for (int64_t i = 0; i < count; ++i) {
      for (int j = 0; j < n; ++j) q_reward_[j] = scale * q(0, i * n + j);
      v_cache_[begin + i] =
          AggregateValues(q_reward_.data(), &cache_mu_(0, i * n), n, s_.aggregate, s_.temperature);
    }
  }
}

void QwrAgent::ComputeTargets(const replay::ReplayBuffer& buffer) {
  const int b = s_.batch_size, t = s_.margin, n = s_.n_samples;
  if (s_.target_cache) {
    for (int slot = 0; slot < b * t; ++slot) v_next_[slot] = v_cache_[next_rows_[slot]];
  } else {
    const Matf& q = target_.Evaluate(next_obs_, next_actions_, n);
    // V_F of every slot, in reward units
    const float scale = static_cast<float>(scale_);
    float* x = q_reward_.data();
    for (int slot = 0; slot < b * t; ++slot) {
      for (int j = 0; j < n; ++j) x[j] = scale * q(0, slot * n + j);
      v_next_[slot] = AggregateValues(x, &next_mu_(0, slot * n), n, s_.aggregate, s_.temperature);
    }
  }
  for (int i = 0; i < b; ++i) {
    for (int k = 0; k < lengths_[i]; ++k) {
      rewards_[k] = buffer.reward(starts_[i] + k);
      terminated_[k] = buffer.terminated(starts_[i] + k);
    }
    targets_[i] = replay::TdLambdaTarget<float>(lengths_[i], rewards_.data(), terminated_.get(),
                                                &v_next_[i * t], static_cast<float>(s_.gamma),
                                                static_cast<float>(s_.td_lambda));
  }
}

double QwrAgent::UpdateCritic(const replay::ReplayBuffer& buffer) {
  const int b = s_.batch_size;
  const Matf& q = critic_.Forward(obs_, actions_, 1);
  // the regression target is divided by the value scale again: the loss is in network units
  const float inv_scale = static_cast<float>(1.0 / scale_);
  double loss = 0;
  for (int i = 0; i < b; ++i) {
    const float err = q(0, i) - targets_[i] * inv_scale;
    loss += double(err) * err;
    dq_(0, i) = 2.0f * err / float(b);
    mean_q_ += q(0, i) * scale_ / b;
    mean_target_ += targets_[i] / double(b);
  }
  critic_.Backward(dq_);
  critic_opt_.Step();
  return loss / b;
}

WeightStats ActorCoefficients(const Eigen::Ref<const Matf>& q, const Eigen::Ref<const Matf>& mu,
                              int n, const QwrSettings& s, Eigen::Ref<Matf> coeffs) {
  const Eigen::Index b = q.cols() / n;
  // advantages in reward units against V̂ = the μ-weighted mean of Q over the samples
  double sum = 0, sq = 0;
  for (Eigen::Index i = 0; i < b; ++i) {
    double v = 0;
    for (int j = 0; j < n; ++j) v += double(mu(0, i * n + j)) * q(0, i * n + j);
    for (int j = 0; j < n; ++j) {
      const double adv = q(0, i * n + j) - v;
      coeffs(0, i * n + j) = static_cast<float>(adv);
      sum += adv;
      sq += adv * adv;
    }
  }
  const double count = double(b) * n;
  const double mean = sum / count;
  const double advantage_std = std::sqrt(std::max(0.0, sq / count - mean * mean));
  WeightTally tally;
  for (Eigen::Index c = 0; c < b * n; ++c) {
    double adv = coeffs(0, c);
    // trax normalizes advantages over the batch before the exponent
    if (s.normalize_advantages) adv = (adv - mean) / (advantage_std + 1e-5);
    const double w = tally.Add(adv, s.beta, s.w_max);
    // E_{a~μ}: 1/n per sample, μ(a) per enumerated action
    coeffs(0, c) = static_cast<float>(w * mu(0, c));
  }
  return tally.Over(count, advantage_std);
}

double QwrAgent::ActorStep(const replay::ReplayBuffer& buffer) {
  const int b = s_.batch_size, n = s_.n_samples;
  for (int i = 0; i < b; ++i) actor_rows_[i] = buffer.SampleStart(rng_, 1);
  normalizer_.Batch(buffer, actor_rows_, actor_obs_);
  // actions from the stored μ, scored by the learned Q (not the buffer action, not π)
  actor_.SampleFromStored(buffer, actor_rows_, n, enumerate_, rng_, actor_actions_, actor_mu_);
  q_ = critic_eval_.Evaluate(actor_obs_, actor_actions_, n);
  q_ *= static_cast<float>(scale_);
  weight_sums_.Accumulate(ActorCoefficients(q_, actor_mu_, n, s_, coeffs_));
  return actor_.Step(actor_obs_, actor_actions_, n, coeffs_, actor_opt_);
}

IterationStats QwrAgent::Train(replay::ReplayBuffer& buffer, int iteration) {
  normalizer_.Update(buffer);
  mean_q_ = mean_target_ = 0;
  weight_sums_ = {};
  double critic_loss = 0, actor_loss = 0;
  for (int i = 0; i < s_.n_critic_steps; ++i) {
    core::ThrowIfStopRequested();
    // hard copy of the target network, no Polyak averaging
    if (i % s_.update_frequency == 0) {
      SyncTarget();
      if (s_.target_cache) RefreshTargetCache(buffer);
    }
    SampleCriticBatch(buffer);
    ComputeTargets(buffer);
    critic_loss += UpdateCritic(buffer);
  }
  critic_eval_.CopyParamsFrom(critic_);
  for (int i = 0; i < s_.n_actor_steps; ++i) {
    core::ThrowIfStopRequested();
    actor_loss += ActorStep(buffer);
  }
  const double nc = std::max(1, s_.n_critic_steps), na = std::max(1, s_.n_actor_steps);
  IterationStats stats = {{"critic_loss", critic_loss / nc},
                          {"actor_loss", actor_loss / na},
                          {"mean_q", mean_q_ / nc},
                          {"mean_target", mean_target_ / nc}};
  weight_sums_.MeanOver(na).AppendTo(stats);
  stats.emplace_back("replay_steps", static_cast<double>(buffer.num_steps()));
  normalizer_.TakeStats(stats);
  AppendFitStats(stats, buffer, normalizer_, actor_);
  return stats;
}

void QwrAgent::Save(core::Writer& out) const {
  out.Tag("qwr_agent");
  rng_.Save(out);
  normalizer_.Save(out);
  actor_.Save(out);
  critic_.Save(out);
  target_.Save(out);
  actor_opt_.Save(out);
  critic_opt_.Save(out);
}

void QwrAgent::Load(core::Reader& in) {
  in.Tag("qwr_agent");
  rng_.Load(in);
  normalizer_.Load(in);
  actor_.Load(in);
  critic_.Load(in);
  target_.Load(in);
  critic_eval_.CopyParamsFrom(critic_);
  actor_opt_.Load(in);
  critic_opt_.Load(in);
}

uint64_t QwrAgent::ParameterHash() const {
  return core::Hasher()
      .Add(actor_.ParameterHash())
      .Add(critic_.ParameterHash())
      .Add(target_.ParameterHash())
      .Digest();
}

bool QwrAgent::ParametersFinite() const {
  return actor_.ParametersFinite() && critic_.ParametersFinite();
}

}  // namespace qwr::algorithms::qwr
