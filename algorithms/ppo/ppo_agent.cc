#include "algorithms/ppo/ppo_agent.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "algorithms/nn/distributions.h"
#include "algorithms/torch_init.h"
#include "core/error.h"
#include "core/hash.h"

namespace qwr::algorithms::ppo {
namespace {

std::vector<int> Sizes(int in, const std::vector<int>& hidden, int out) {
  std::vector<int> sizes = {in};
  sizes.insert(sizes.end(), hidden.begin(), hidden.end());
  sizes.push_back(out);
  return sizes;
}

int CheckedActionDim(const core::Spaces& spaces) {
  if (spaces.action.discrete()) {
    throw core::UsageError("ppo: needs continuous (Box) actions; this environment has " +
                           spaces.action.ToString());
  }
  return spaces.action.size();
}

nn::AdamOptions AdamOf(const PpoSettings& s) {
  nn::AdamOptions o;
  o.learning_rate = s.learning_rate;
  o.eps = s.adam_eps;
  o.clip_norm = s.max_grad_norm;
  return o;
}

// layer_init (:106-109): orthogonal weights with gain sqrt(2), the output layer's `last_gain`
void OrthogonalMlp(nn::Mlp<float>& mlp, double last_gain, core::Rng& rng) {
  for (int i = 0; i < mlp.num_layers(); ++i) {
    OrthogonalInit(mlp.layer(i), i + 1 == mlp.num_layers() ? last_gain : std::sqrt(2.0),
                   /*bias=*/0.0, rng);
  }
}

}  // namespace

// --- RunningMeanStd

RunningMeanStd::RunningMeanStd(int dim) : mean_(dim, 0.0), var_(dim, 1.0) {}

void RunningMeanStd::Update(std::span<const double> x) {
  // update_mean_var_count_from_moments with batch_count 1 and batch_var 0
  const double total = count_ + 1.0;
  for (size_t i = 0; i < mean_.size(); ++i) {
    const double delta = x[i] - mean_[i];
    const double m2 = var_[i] * count_ + delta * delta * count_ * 1.0 / total;
    mean_[i] += delta / total;
    var_[i] = m2 / total;
  }
  count_ = total;
}

void RunningMeanStd::Save(core::Writer& out) const {
  out.Vec(mean_);
  out.Vec(var_);
  out.F64(count_);
}

void RunningMeanStd::Load(core::Reader& in) {
  const size_t dim = mean_.size();
  mean_ = in.Vec<double>();
  var_ = in.Vec<double>();
  count_ = in.F64();
  if (mean_.size() != dim || var_.size() != dim) in.Fail("RunningMeanStd: dimension mismatch");
}

// --- the update's pieces

void ComputeGae(std::span<const float> rewards, std::span<const uint8_t> done,
                std::span<const float> values, float next_value, double gamma, double lambda,
                std::span<float> advantages) {
  const int n = static_cast<int>(rewards.size());
  const float g = static_cast<float>(gamma), gl = static_cast<float>(gamma * lambda);
  float last = 0;
  for (int t = n - 1; t >= 0; --t) {
    const float next_nonterminal = done[t] ? 0.0f : 1.0f;
    const float next_v = t == n - 1 ? next_value : values[t + 1];
    const float delta = rewards[t] + g * next_v * next_nonterminal - values[t];
    last = delta + gl * next_nonterminal * last;
    advantages[t] = last;
  }
}

Surrogate ClippedSurrogate(double ratio, double advantage, double clip) {
  const double lo = 1 - clip, hi = 1 + clip;
  const double clamped = std::clamp(ratio, lo, hi);
  const double l1 = -advantage * ratio, l2 = -advantage * clamped;
  const double g1 = -advantage;
  const double g2 = ratio >= lo && ratio <= hi ? -advantage : 0.0;
  Surrogate out;
  out.loss = std::max(l1, l2);
  out.dloss_dratio = l1 > l2 ? g1 : l1 < l2 ? g2 : 0.5 * (g1 + g2);
  return out;
}

double AnnealedLearningRate(const PpoSettings& s, int64_t update) {
  if (!s.anneal_lr) return s.learning_rate;
  const int64_t iterations = std::max<int64_t>(1, s.anneal_steps / s.num_steps);
  const double frac = 1.0 - double(update - 1) / double(iterations);
  return std::max(0.0, frac) * s.learning_rate;
}

// --- PpoAgent

PpoAgent::PpoAgent(const PpoSettings& settings, const core::Spaces& spaces, uint64_t seed)
    : s_(settings),
      obs_dim_(spaces.obs_size()),
      action_dim_(CheckedActionDim(spaces)),
      init_rng_(core::Rng::Derive(seed, "init")),
      rng_(core::Rng::Derive(seed, "agent")),
      actor_(Sizes(obs_dim_, settings.hidden, action_dim_), nn::ActivationKind::kTanh, false),
      critic_(Sizes(obs_dim_, settings.hidden, 1), nn::ActivationKind::kTanh, false),
      log_std_(Eigen::VectorXf::Zero(action_dim_)),
      log_std_grad_(Eigen::VectorXf::Zero(action_dim_)),
      params_([this] {
        nn::ParamList<float> p;
        critic_.AppendParams(p);
        actor_.AppendParams(p);
        p.push_back(nn::ViewOf<float>(log_std_, log_std_grad_));
        return p;
      }()),
      opt_(params_, AdamOf(settings)),
      obs_rms_(obs_dim_),
      ret_rms_(1) {
  nn::ConfigureEigenForReproducibility();
  const int n = s_.num_steps;
  if (n / s_.num_minibatches < 1) {
    throw core::UsageError("ppo: num_minibatches (" + std::to_string(s_.num_minibatches) +
                           ") exceeds num_steps (" + std::to_string(n) + ")");
  }
  // Agent.__init__ (:115-129): the critic first, then the actor mean; log-std starts at 0
  OrthogonalMlp(critic_, /*last_gain=*/1.0, init_rng_);
  OrthogonalMlp(actor_, /*last_gain=*/0.01, init_rng_);

  r_obs_.resize(obs_dim_, n);
  r_act_.resize(action_dim_, n);
  r_logp_.resize(n);
  r_value_.resize(n);
  rewards_.resize(n);
  adv_.resize(n);
  returns_.resize(n);
  done_.resize(n);
  perm_.resize(n);
  act_obs_.resize(obs_dim_);
  act_mean_.resize(action_dim_);
  for (int i = 0; i + 1 < actor_.num_layers(); ++i) act_h_.emplace_back(actor_.layer(i).out());
  act_a_.resize(action_dim_, 1);
  act_lp_.resize(1, 1);
  act_value_.resize(1);
  tail_scratch_.resize(obs_dim_);
  dls_.resize(action_dim_);
}

DataSchedule PpoAgent::schedule() const {
  // the buffer keeps at least the current rollout's rewards and episode ends
  return {s_.steps_per_iteration,
          {replay::Capacity::Kind::kSteps, s_.num_steps},
          /*train_every=*/s_.num_steps};
}

void PpoAgent::NormalizeInto(std::span<const double> obs, bool update) {
  if (!s_.normalize_obs) {
    for (int i = 0; i < obs_dim_; ++i) act_obs_(i) = static_cast<float>(obs[i]);
    return;
  }
  // NormalizeObservation then TransformObservation's clip (:97-98)
  if (update) obs_rms_.Update(obs);
  for (int i = 0; i < obs_dim_; ++i) {
    const double z = (obs[i] - obs_rms_.mean(i)) / std::sqrt(obs_rms_.var(i) + 1e-8);
    act_obs_(i) = static_cast<float>(std::clamp(z, -s_.obs_clip, s_.obs_clip));
  }
}

float PpoAgent::ActForward(bool value) {
  // one column by matrix-vector products, so the training workspaces keep their shapes
  auto run = [this](nn::Mlp<float>& mlp, Eigen::VectorXf& out) {
    const Eigen::VectorXf* x = &act_obs_;
    for (int i = 0; i + 1 < mlp.num_layers(); ++i) {
      if (static_cast<int>(act_h_.size()) <= i) act_h_.emplace_back(mlp.layer(i).out());
      act_h_[i].noalias() = mlp.layer(i).w() * *x;
      act_h_[i] = (act_h_[i] + mlp.layer(i).b()).array().tanh().matrix();
      x = &act_h_[i];
    }
    const nn::Dense<float>& last = mlp.layer(mlp.num_layers() - 1);
    out.noalias() = last.w() * *x;
    out += last.b();
  };
  run(actor_, act_mean_);
  if (!value) return 0;
  Eigen::VectorXf& v = act_value_;
  run(critic_, v);
  return v(0);
}

void PpoAgent::Act(std::span<const double> obs, ActMode mode, std::span<double> action,
                   std::span<float> dist_params) {
  const bool explore = mode == ActMode::kExplore;
  // the statistics are frozen in evaluation; after a rollout's end the observation acted on
  // next was already counted when its value was bootstrapped
  NormalizeInto(obs, explore && !tail_counted_);
  if (explore) tail_counted_ = false;
  ActForward(/*value=*/false);
  const int a = action_dim_;
  for (int d = 0; d < a; ++d) {
    dist_params[d] = act_mean_(d);
    dist_params[a + d] = log_std_(d);
  }
  if (!explore) {
    for (int d = 0; d < a; ++d) action[d] = act_mean_(d);
    return;
  }
  if (filled_ >= s_.num_steps) throw std::logic_error("PpoAgent: rollout overflow");
  // get_action_and_value (:134-141): sample, its log-probability and V(s)
  for (int d = 0; d < a; ++d) {
    act_a_(d, 0) = act_mean_(d) + std::exp(log_std_(d)) * static_cast<float>(rng_.Normal());
  }
  const Eigen::Map<const Matf> mean(act_mean_.data(), a, 1);
  nn::DiagGaussian<float>::LogProb(mean, log_std_, act_a_, act_lp_);
  const float value = ActForward(/*value=*/true);
  r_obs_.col(filled_) = act_obs_;
  r_act_.col(filled_) = act_a_.col(0);
  r_logp_[filled_] = act_lp_(0, 0);
  r_value_[filled_] = value;
  ++filled_;
  for (int d = 0; d < a; ++d) action[d] = act_a_(d, 0);
}

void PpoAgent::TrainStep(replay::ReplayBuffer& buffer, int64_t /*env_steps*/) {
  const int n = s_.num_steps;
  if (filled_ != n) throw std::logic_error("PpoAgent: TrainStep before the rollout is full");
  // the rollout's rewards and episode ends: the newest n step rows of the buffer
  int t = n;
  int64_t newest = -1;
  for (int64_t r = buffer.size() - 1; r >= 0 && t > 0; --r) {
    if (!buffer.has_action(r)) continue;
    if (newest < 0) newest = r;
    --t;
    rewards_[t] = buffer.reward(r);
    done_[t] = buffer.terminated(r) || buffer.truncated(r);
    // reuse adv_ to carry the termination flag for the reward scaling below
    adv_[t] = buffer.terminated(r) ? 1.0f : 0.0f;
  }
  if (t != 0) throw std::logic_error("PpoAgent: the buffer lost part of the rollout");
  if (s_.normalize_reward) {
    // NormalizeReward (gymnasium 0.29.1: the return restarts at terminations only) then
    // TransformReward's clip (:99-100)
    for (int i = 0; i < n; ++i) {
      ret_acc_ = ret_acc_ * s_.gamma * (1.0 - adv_[i]) + rewards_[i];
      const double ret[] = {ret_acc_};
      ret_rms_.Update(ret);
      const double scaled = rewards_[i] / std::sqrt(ret_rms_.var(0) + 1e-8);
      rewards_[i] = static_cast<float>(std::clamp(scaled, -s_.reward_clip, s_.reward_clip));
    }
  }
  // V of the state after the rollout (:233-234): the open episode's current observation,
  // which enters the statistics now, as the wrapper counted it when the env returned it
  float next_value = 0;
  if (!done_[n - 1]) {
    if (!buffer.has_open_tail() || buffer.has_next_row(newest)) {
      throw std::logic_error("PpoAgent: no observation after the rollout");
    }
    std::vector<double>& tail = tail_scratch_;
    tail.assign(buffer.open_tail(), buffer.open_tail() + obs_dim_);
    NormalizeInto(tail, /*update=*/true);
    tail_counted_ = true;
    ActForward(/*value=*/true);
    next_value = act_value_(0);
  }
  ComputeGae(rewards_, done_, r_value_, next_value, s_.gamma, s_.gae_lambda, adv_);
  for (int i = 0; i < n; ++i) returns_[i] = adv_[i] + r_value_[i];

  ++updates_;
  const double lr = AnnealedLearningRate(s_, updates_);
  opt_.set_learning_rate(lr);
  for (int i = 0; i < n; ++i) perm_[i] = i;
  sums_ = Sums{};
  const int m = n / s_.num_minibatches;
  for (int epoch = 0; epoch < s_.update_epochs; ++epoch) {
    // np.random.shuffle: Fisher-Yates from the end
    for (int i = n - 1; i > 0; --i) {
      std::swap(perm_[i], perm_[static_cast<int>(rng_.UniformInt(uint64_t(i) + 1))]);
    }
    for (int start = 0; start < n; start += m) {
      const int end = std::min(n, start + m);
      Minibatch(std::span<const int>(perm_).subspan(start, end - start));
    }
  }
  // explained variance of the rollout's values (:310-312)
  double mr = 0, md = 0;
  for (int i = 0; i < n; ++i) mr += returns_[i] / n, md += (returns_[i] - r_value_[i]) / n;
  double vr = 0, vd = 0;
  for (int i = 0; i < n; ++i) {
    vr += (returns_[i] - mr) * (returns_[i] - mr) / n;
    const double d = returns_[i] - r_value_[i] - md;
    vd += d * d / n;
  }
  const double mb = std::max(1.0, sums_.minibatches);
  last_ = {{"updates", double(updates_)},
           {"learning_rate", lr},
           {"policy_loss", sums_.pg_loss / mb},
           {"value_loss", sums_.v_loss / mb},
           {"policy_entropy", sums_.entropy / mb},
           {"approx_kl", sums_.approx_kl / mb},
           {"clip_fraction", sums_.clipfrac / mb},
           {"explained_variance", vr == 0 ? 0.0 : 1.0 - vd / vr},
           {"policy_log_std", double(log_std_.mean())}};
  filled_ = 0;
}

void PpoAgent::Minibatch(std::span<const int> idx) {
  const int m = static_cast<int>(idx.size());
  const int a = action_dim_;
  mb_obs_.resize(obs_dim_, m);
  mb_act_.resize(a, m);
  logp_.resize(1, m);
  dlogp_.resize(1, m);
  dmean_.resize(a, m);
  dv_.resize(1, m);
  mb_adv_.resize(m);
  for (int j = 0; j < m; ++j) {
    mb_obs_.col(j) = r_obs_.col(idx[j]);
    mb_act_.col(j) = r_act_.col(idx[j]);
    mb_adv_[j] = adv_[idx[j]];
  }
  if (s_.norm_adv) {
    // (A - mean) / (std + 1e-8) with torch's unbiased std (:276-277)
    double mean = 0, sq = 0;
    for (float v : mb_adv_) mean += v / m;
    for (float v : mb_adv_) sq += (v - mean) * (v - mean);
    const double std = m > 1 ? std::sqrt(sq / (m - 1)) : 0.0;
    for (float& v : mb_adv_) v = static_cast<float>((v - mean) / (std + 1e-8));
  }
  // policy: the clipped surrogate; its gradient in log π is dL/dratio · ratio
  const Matf& mean = actor_.Forward(mb_obs_);
  nn::DiagGaussian<float>::LogProb(mean, log_std_, mb_act_, logp_);
  double pg = 0, kl = 0, clipped = 0;
  for (int j = 0; j < m; ++j) {
    const double logratio = double(logp_(0, j)) - r_logp_[idx[j]];
    const double ratio = std::exp(logratio);
    kl += ((ratio - 1) - logratio) / m;
    clipped += std::abs(ratio - 1.0) > s_.clip_coef ? 1.0 / m : 0.0;
    const Surrogate sg = ClippedSurrogate(ratio, mb_adv_[j], s_.clip_coef);
    pg += sg.loss / m;
    dlogp_(0, j) = static_cast<float>(sg.dloss_dratio * ratio / m);
  }
  nn::DiagGaussian<float>::LogProbGrad(mean, log_std_, mb_act_, dlogp_, dmean_, dls_);
  // the entropy bonus: -ent_coef · mean(Σ log_std + const)
  log_std_grad_ = dls_.array() - static_cast<float>(s_.ent_coef);
  actor_.Backward(mb_obs_, dmean_, /*need_dx=*/false);

  // value: 0.5 · mean(max((v - R)², (v_old + clip(v - v_old, ±c) - R)²)) (:285-297)
  const Matf& v = critic_.Forward(mb_obs_);
  double vloss = 0;
  const double c = s_.clip_coef, scale = s_.vf_coef / m;
  for (int j = 0; j < m; ++j) {
    const double nv = v(0, j), ret = returns_[idx[j]], old = r_value_[idx[j]];
    const double e1 = nv - ret;
    double grad = e1;
    double loss = e1 * e1;
    if (s_.clip_vloss) {
      const double diff = nv - old;
      const double e2 = old + std::clamp(diff, -c, c) - ret;
      const double g2 = std::abs(diff) <= c ? e2 : 0.0;
      loss = std::max(e1 * e1, e2 * e2);
      grad = e1 * e1 > e2 * e2 ? e1 : e1 * e1 < e2 * e2 ? g2 : 0.5 * (e1 + g2);
    }
    vloss += 0.5 * loss / m;
    dv_(0, j) = static_cast<float>(scale * grad);
  }
  critic_.Backward(mb_obs_, dv_, /*need_dx=*/false);
  opt_.Step();

  sums_.minibatches += 1;
  sums_.pg_loss += pg;
  sums_.v_loss += vloss;
  sums_.entropy += nn::DiagGaussian<float>::Entropy(log_std_);
  sums_.approx_kl += kl;
  sums_.clipfrac += clipped;
}

IterationStats PpoAgent::Train(replay::ReplayBuffer& buffer, int /*iteration*/) {
  IterationStats stats = last_;
  if (stats.empty()) {
    // before the first update: the same keys, nothing learned yet
    stats = {{"updates", 0.0},
             {"learning_rate", AnnealedLearningRate(s_, 1)},
             {"policy_loss", 0.0},
             {"value_loss", 0.0},
             {"policy_entropy", nn::DiagGaussian<float>::Entropy(log_std_)},
             {"approx_kl", 0.0},
             {"clip_fraction", 0.0},
             {"explained_variance", 0.0},
             {"policy_log_std", double(log_std_.mean())}};
  }
  stats.emplace_back("rollout_filled", double(filled_));
  stats.emplace_back("replay_steps", static_cast<double>(buffer.num_steps()));
  return stats;
}

void PpoAgent::Save(core::Writer& out) const {
  out.Tag("ppo_agent");
  rng_.Save(out);
  nn::SaveParams(out, params_);
  opt_.Save(out);
  obs_rms_.Save(out);
  ret_rms_.Save(out);
  out.F64(ret_acc_);
  out.U8(tail_counted_);
  out.I64(updates_);
  // the partial rollout
  out.I64(filled_);
  out.Array(std::span<const float>(r_obs_.data(), size_t(obs_dim_) * filled_));
  out.Array(std::span<const float>(r_act_.data(), size_t(action_dim_) * filled_));
  out.Array(std::span<const float>(r_logp_.data(), filled_));
  out.Array(std::span<const float>(r_value_.data(), filled_));
  out.U64(last_.size());
  for (const auto& [k, v] : last_) {
    out.Str(k);
    out.F64(v);
  }
}

void PpoAgent::Load(core::Reader& in) {
  in.Tag("ppo_agent");
  rng_.Load(in);
  nn::LoadParams(in, params_);
  opt_.Load(in);
  obs_rms_.Load(in);
  ret_rms_.Load(in);
  ret_acc_ = in.F64();
  tail_counted_ = in.U8() != 0;
  updates_ = in.I64();
  filled_ = static_cast<int>(in.I64());
  if (filled_ < 0 || filled_ > s_.num_steps) in.Fail("PpoAgent: bad rollout length");
  in.ArrayInto(std::span<float>(r_obs_.data(), size_t(obs_dim_) * filled_));
  in.ArrayInto(std::span<float>(r_act_.data(), size_t(action_dim_) * filled_));
  in.ArrayInto(std::span<float>(r_logp_.data(), filled_));
  in.ArrayInto(std::span<float>(r_value_.data(), filled_));
  const uint64_t k = in.U64();
  last_.clear();
  for (uint64_t i = 0; i < k; ++i) {
    std::string key = in.Str();
    last_.emplace_back(std::move(key), in.F64());
  }
}

uint64_t PpoAgent::ParameterHash() const { return nn::HashParams(params_); }

bool PpoAgent::ParametersFinite() const { return nn::ParamsFinite(params_); }

}  // namespace qwr::algorithms::ppo
