#include "algorithms/awr/awr_agent.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "algorithms/replay/td_lambda.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/interrupt.h"

namespace qwr::algorithms::awr {

// --- ValueNetwork

ValueNetwork::ValueNetwork(const nn::BodySpec& body, double head_init, core::Rng& rng)
    : body_(body), head_(body_.out_size(), 1) {
  body_.Init(nn::InitScheme::kGlorotUniform, rng);
  if (head_init > 0) {
    head_.InitUniform(head_init, rng);  // trax Value's head_init_range (models/rl.py:110-120)
  } else {
    head_.Init(nn::InitScheme::kGlorotUniform, rng);  // xbpeng awr_agent.py:207-208
  }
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

nn::ConstParamList<float> ValueNetwork::Params() const {
  nn::ConstParamList<float> params;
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
      critic_(MakeBody(spaces.obs_shape, settings.hidden), settings.value_head_init, init_rng_) {
  nn::ConfigureEigenForReproducibility();
  if (s_.policy_arch == PolicyArch::kTable) {
    if (!spaces.action.discrete() || s_.variant != Variant::kXbpeng) {
      throw core::UsageError(
          "awr: policy_arch = table needs discrete actions and variant = xbpeng");
    }
    table_.emplace(spaces.obs_size(), spaces.action.n);
  }
  if (s_.optimizer == awr::Optimizer::kAdam) {
    actor_opt_ = algorithms::Optimizer::Adam(actor_.Params(), s_.actor_lr, s_.grad_clip);
    critic_opt_ = algorithms::Optimizer::Adam(critic_.Params(), s_.critic_lr, s_.grad_clip);
  } else {
    actor_opt_ =
        algorithms::Optimizer::Sgd(actor_.Params(), s_.actor_lr, s_.momentum, s_.grad_clip);
    critic_opt_ =
        algorithms::Optimizer::Sgd(critic_.Params(), s_.critic_lr, s_.momentum, s_.grad_clip);
  }
  const int b = s_.batch_size, t = s_.margin;
  if (s_.variant == Variant::kTrax) {
    // the target network starts as a copy of the critic (its own init draws are discarded)
    core::Rng unused(/*seed=*/0);
    target_ = std::make_unique<ValueNetwork>(MakeBody(spaces.obs_shape, settings.hidden),
                                             settings.value_head_init, unused);
    nn::CopyParamValues(critic_.Params(), target_->Params());
    next_rows_.resize(b * t);
    lengths_.resize(b);
    targets_.resize(b);
    v_next_.resize(b * t);
    slice_rewards_.resize(t);
    slice_terminated_ = std::make_unique<bool[]>(t);
    next_obs_.resize(spaces.obs_size(), b * t);
  }
  adv_.resize(b);
  rows_.resize(b);
  obs_.resize(spaces.obs_size(), b);
  actor_obs_.resize(spaces.obs_size(), b);
  actions_.resize(actor_.action_rows(), b);
  coeffs_.resize(1, b);
  dv_.resize(1, b);
  act_obs_.resize(spaces.obs_size(), 1);
}

DataSchedule AwrAgent::schedule() const {
  if (s_.replay_iterations > 0) {
    return {s_.steps_per_iteration, {replay::Capacity::Kind::kIterations, s_.replay_iterations}};
  }
  return {s_.steps_per_iteration, {replay::Capacity::Kind::kSteps, s_.replay_steps}};
}

void AwrAgent::Act(std::span<const double> obs, ActMode mode, std::span<double> action,
                   std::span<float> dist_params) {
  normalizer_.One(obs, act_obs_, /*record=*/mode == ActMode::kExplore);
  if (table_) return table_->Act(obs, act_obs_, mode, rng_, action, dist_params);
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
  // sized once for batch_size; another size (the Theorem 1 test's) resizes them once
  actor_obs_.resize(spaces_.obs_size(), b);
  actions_.resize(actor_.action_rows(), b);
  coeffs_.resize(1, b);
  normalizer_.Batch(buffer, rows, actor_obs_);
  for (int i = 0; i < b; ++i) {
    for (int d = 0; d < actions_.rows(); ++d) actions_(d, i) = buffer.action(rows[i])[d];
    // w = min(exp(adv / β), w_max); the loss is -mean(w log π(a|s)) on buffer actions
    coeffs_(0, i) = static_cast<float>(ClippedWeight(normalized_advantages[i], s_.beta, s_.w_max));
  }
  return actor_.Step(actor_obs_, actions_, /*n=*/1, coeffs_, actor_opt_, s_.action_bound_penalty);
}

void AwrAgent::CollectEpochRows(const replay::ReplayBuffer& buffer, int horizon) {
  std::vector<int64_t>& rows = epochs_.mutable_rows();
  rows.clear();
  for (int64_t r = 0; r < buffer.size(); ++r) {
    if (buffer.SliceLength(r, horizon) > 0) rows.push_back(r);
  }
}

void AwrAgent::SampleRows(const replay::ReplayBuffer& buffer, int step, int horizon) {
  if (s_.shuffled_epochs) {
    epochs_.Fill(step, rng_, rows_);
    return;
  }
  for (int64_t& row : rows_) row = buffer.SampleStart(rng_, horizon);
}

IterationStats AwrAgent::Train(replay::ReplayBuffer& buffer, int iteration) {
  normalizer_.Update(buffer);
  int64_t new_samples = 0;
  for (int64_t r = buffer.first_row_of_iteration(); r < buffer.size(); ++r) {
    new_samples += buffer.has_action(r);
  }
  IterationStats stats = s_.variant == Variant::kTrax ? TrainTrax(buffer, new_samples)
                                                      : TrainXbpeng(buffer, new_samples);
  stats.emplace_back("replay_steps", static_cast<double>(buffer.num_steps()));
  normalizer_.TakeStats(stats);
  if (table_) {
    AppendTableFitStats(stats, buffer, *table_);
  } else {
    AppendFitStats(stats, buffer, normalizer_, actor_);
  }
  return stats;
}

IterationStats AwrAgent::TrainXbpeng(const replay::ReplayBuffer& buffer, int64_t new_samples) {
  const int b = s_.batch_size;
  const float inv_scale = static_cast<float>(1.0 / scale_);
  if (s_.shuffled_epochs) CollectEpochRows(buffer, /*horizon=*/1);

  // critic: regression on returns computed once with the current V and held fixed
  ComputeReturns(buffer);
  double critic_loss = 0, mean_target = 0;
  const int critic_steps = ScaledSteps(s_.critic_steps, new_samples);
  for (int step = 0; step < critic_steps; ++step) {
    core::ThrowIfStopRequested();
    SampleRows(buffer, step, /*horizon=*/1);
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
  if (table_) return TrainTable(buffer, critic_loss, critic_steps, mean_target, std, mean_v, count);
  double actor_loss = 0;
  WeightTally tally;
  const int actor_steps = ScaledSteps(s_.actor_steps, new_samples);
  for (int step = 0; step < actor_steps; ++step) {
    core::ThrowIfStopRequested();
    SampleRows(buffer, step, /*horizon=*/1);
    for (int i = 0; i < b; ++i) {
      adv_[i] = advantages_[rows_[i]];
      tally.Add(adv_[i], s_.beta, s_.w_max);
    }
    actor_loss += ActorStepOn(buffer, rows_, adv_);
  }
  IterationStats stats = {{"critic_loss", critic_loss / std::max(1, critic_steps)},
                          {"actor_loss", actor_loss / std::max(1, actor_steps)},
                          {"mean_q", mean_v / std::max(1.0, count)},
                          {"mean_target", mean_target}};
  tally.Over(std::max(1, actor_steps) * double(b), std).AppendTo(stats);
  return stats;
}

void AwrAgent::SliceTargets(const replay::ReplayBuffer& buffer) {
  const int b = s_.batch_size, t = s_.margin;
  for (int i = 0; i < b; ++i) {
    lengths_[i] = buffer.SliceLength(rows_[i], t);
    // slot k holds s_{k+1}; slots past an episode end repeat the last real next state
    for (int k = 0; k < t; ++k) next_rows_[i * t + k] = rows_[i] + std::min(k, lengths_[i] - 1) + 1;
  }
  normalizer_.Batch(buffer, next_rows_, next_obs_);
  const Matf& v = target_->Forward(next_obs_);
  for (int slot = 0; slot < b * t; ++slot) v_next_[slot] = static_cast<float>(v(0, slot) * scale_);
  for (int i = 0; i < b; ++i) {
    for (int k = 0; k < lengths_[i]; ++k) {
      slice_rewards_[k] = buffer.reward(rows_[i] + k);
      slice_terminated_[k] = buffer.terminated(rows_[i] + k);
    }
    // trax advantages.py td_lambda over the slice (our truncations bootstrap; see td_lambda.h)
    targets_[i] = replay::TdLambdaTarget<float>(
        lengths_[i], slice_rewards_.data(), slice_terminated_.get(), &v_next_[i * t],
        static_cast<float>(s_.gamma), static_cast<float>(s_.td_lambda));
  }
}

std::vector<float> AwrAgent::SliceTargetsOf(const replay::ReplayBuffer& buffer,
                                            std::span<const int64_t> starts) {
  if (!target_ || static_cast<int>(starts.size()) != s_.batch_size) {
    throw std::logic_error("SliceTargetsOf: the trax variant and batch_size starts");
  }
  std::copy(starts.begin(), starts.end(), rows_.begin());
  SliceTargets(buffer);
  return targets_;
}

IterationStats AwrAgent::TrainTrax(const replay::ReplayBuffer& buffer, int64_t new_samples) {
  const int b = s_.batch_size, t = s_.margin;
  const float inv_scale = static_cast<float>(1.0 / scale_);
  if (s_.shuffled_epochs) CollectEpochRows(buffer, t);

  // critic: TD(λ) regression toward the target network's slice targets, the target synced
  // every update_frequency steps (value_evals_per_epoch, actor_critic.py:346-375)
  double critic_loss = 0, mean_target = 0, mean_v = 0;
  const int critic_steps = ScaledSteps(s_.critic_steps, new_samples);
  for (int step = 0; step < critic_steps; ++step) {
    core::ThrowIfStopRequested();
    if (step % s_.update_frequency == 0) nn::CopyParamValues(critic_.Params(), target_->Params());
    SampleRows(buffer, step, t);
    SliceTargets(buffer);
    normalizer_.Batch(buffer, rows_, obs_);
    const Matf& v = critic_.Forward(obs_);
    double loss = 0;
    for (int i = 0; i < b; ++i) {
      // trax's value loss: mean squared error in network units (targets / value scale)
      const float err = v(0, i) - targets_[i] * inv_scale;
      loss += double(err) * err;
      dv_(0, i) = 2.0f * err / float(b);
      mean_target += targets_[i] / (double(b) * critic_steps);
      mean_v += v(0, i) * scale_ / (double(b) * critic_steps);
    }
    critic_.Backward(obs_, dv_);
    critic_opt_.Step();
    critic_loss += loss / b;
  }
  // the policy's values come from the synced network (actor_critic.py:386-388)
  nn::CopyParamValues(critic_.Params(), target_->Params());

  // actor: advantages = slice TD(λ) return − V(s), normalized per batch
  // (AdvantageBasedActorCriticAgent, actor_critic.py:462-513)
  double actor_loss = 0, adv_std = 0;
  WeightTally tally;
  const int actor_steps = ScaledSteps(s_.actor_steps, new_samples);
  for (int step = 0; step < actor_steps; ++step) {
    core::ThrowIfStopRequested();
    SampleRows(buffer, step, t);
    SliceTargets(buffer);
    normalizer_.Batch(buffer, rows_, obs_);
    const Matf& v = target_->Forward(obs_);
    double sum = 0, sq = 0;
    for (int i = 0; i < b; ++i) {
      adv_[i] = targets_[i] - v(0, i) * scale_;
      sum += adv_[i], sq += adv_[i] * adv_[i];
    }
    const double mean = sum / b, std = std::sqrt(std::max(0.0, sq / b - mean * mean));
    adv_std += std;
    for (int i = 0; i < b; ++i) {
      adv_[i] = (adv_[i] - mean) / (std + 1e-5);
      tally.Add(adv_[i], s_.beta, s_.w_max);
    }
    actor_loss += ActorStepOn(buffer, rows_, adv_);
  }
  IterationStats stats = {{"critic_loss", critic_loss / std::max(1, critic_steps)},
                          {"actor_loss", actor_loss / std::max(1, actor_steps)},
                          {"mean_q", mean_v},
                          {"mean_target", mean_target}};
  tally.Over(std::max(1, actor_steps) * double(b), adv_std / std::max(1, actor_steps))
      .AppendTo(stats);
  return stats;
}

IterationStats AwrAgent::TrainTable(const replay::ReplayBuffer& buffer, double critic_loss,
                                    int critic_steps, double mean_target, double std, double mean_v,
                                    double count) {
  // the exact maximizer of the actor objective over every step row (table_policy.h), with the
  // weights of ActorStepOn
  std::vector<double> weights(buffer.size(), 0.0);
  WeightTally tally;
  for (int64_t r = 0; r < buffer.size(); ++r) {
    if (buffer.has_action(r)) weights[r] = tally.Add(advantages_[r], s_.beta, s_.w_max);
  }
  table_->Fit(buffer, weights, normalizer_);
  // -mean(w log π(a|s)) over the step rows at the fitted table
  double actor_loss = 0;
  std::vector<float> logits(table_->actions());
  Matf obs(spaces_.obs_size(), 1);
  for (int64_t r = 0; r < buffer.size(); ++r) {
    if (!buffer.has_action(r)) continue;
    std::vector<double> raw(buffer.obs(r), buffer.obs(r) + spaces_.obs_size());
    normalizer_.One(raw, obs);
    table_->Logits({buffer.obs(r), static_cast<size_t>(spaces_.obs_size())}, obs, logits);
    const int a = static_cast<int>(buffer.action(r)[0]);
    double z = 0;
    const float top = *std::max_element(logits.begin(), logits.end());
    for (float l : logits) z += std::exp(double(l) - top);
    actor_loss -= weights[r] * (double(logits[a]) - top - std::log(z));
  }
  const double n = std::max(1.0, count);
  IterationStats stats = {{"critic_loss", critic_loss / std::max(1, critic_steps)},
                          {"actor_loss", actor_loss / n},
                          {"mean_q", mean_v / n},
                          {"mean_target", mean_target}};
  tally.Over(n, std).AppendTo(stats);
  stats.emplace_back("table_rows", static_cast<double>(table_->size()));
  return stats;
}

void AwrAgent::Save(core::Writer& out) const {
  out.Tag("awr_agent");
  rng_.Save(out);
  normalizer_.Save(out);
  actor_.Save(out);
  if (table_) table_->Save(out);
  nn::SaveParams(out, critic_.Params());
  actor_opt_.Save(out);
  critic_opt_.Save(out);
}

void AwrAgent::Load(core::Reader& in) {
  in.Tag("awr_agent");
  rng_.Load(in);
  normalizer_.Load(in);
  actor_.Load(in);
  if (table_) table_->Load(in);
  nn::LoadParams(in, critic_.Params());
  // between iterations the target network equals the critic
  if (target_) nn::CopyParamValues(critic_.Params(), target_->Params());
  actor_opt_.Load(in);
  critic_opt_.Load(in);
}

uint64_t AwrAgent::ParameterHash() const {
  core::Hasher h;
  h.Add(actor_.ParameterHash()).Add(nn::HashParams(critic_.Params()));
  if (table_) h.Add(table_->ParameterHash());
  return h.Digest();
}

bool AwrAgent::ParametersFinite() const {
  return actor_.ParametersFinite() && nn::ParamsFinite(critic_.Params()) &&
         (!table_ || table_->ParametersFinite());
}

}  // namespace qwr::algorithms::awr
