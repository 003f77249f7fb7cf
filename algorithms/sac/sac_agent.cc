#include "algorithms/sac/sac_agent.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <stdexcept>

#include "algorithms/torch_init.h"
#include "core/error.h"
#include "core/hash.h"

namespace qwr::algorithms::sac {
namespace {

std::vector<int> Sizes(int in, const std::vector<int>& hidden, int out) {
  std::vector<int> sizes = {in};
  sizes.insert(sizes.end(), hidden.begin(), hidden.end());
  if (out > 0) sizes.push_back(out);
  return sizes;
}

nn::ParamList<float> ParamsOf(std::initializer_list<nn::Mlp<float>*> mlps,
                              nn::Dense<float>* dense = nullptr) {
  nn::ParamList<float> out;
  for (auto* m : mlps) m->AppendParams(out);
  if (dense) dense->AppendParams(out);
  return out;
}

nn::AdamOptions AdamOf(double lr, double eps) {
  nn::AdamOptions o;
  o.learning_rate = lr;
  o.eps = eps;
  return o;
}

int CheckedActionDim(const core::Spaces& spaces) {
  if (spaces.action.discrete()) {
    throw core::UsageError("sac: needs continuous (Box) actions; this environment has " +
                           spaces.action.ToString());
  }
  return spaces.action.size();
}

}  // namespace

// --- SquashedGaussian

void SquashedGaussian::Forward(const Eigen::Ref<const Matf>& head, const Eigen::Ref<const Matf>& xi,
                               Eigen::Ref<Matf> log_std, Eigen::Ref<Matf> y,
                               Eigen::Ref<Matf> action, Eigen::Ref<Matf> logp) const {
  const int a_dim = static_cast<int>(xi.rows());
  const float half_log_2pi = 0.5f * std::log(2.0f * static_cast<float>(M_PI));
  for (Eigen::Index b = 0; b < xi.cols(); ++b) {
    float lp = 0;
    for (int d = 0; d < a_dim; ++d) {
      const float mean = head(d, b);
      // sac_continuous_action.py:134-135
      const float ls = lo + 0.5f * (hi - lo) * (std::tanh(head(a_dim + d, b)) + 1.0f);
      const float sigma = std::exp(ls);
      const float u = mean + sigma * xi(d, b);
      const float t = std::tanh(u);
      log_std(d, b) = ls;
      y(d, b) = t;
      action(d, b) = scale(d) * t + bias(d);
      // Normal(mean, σ).log_prob(u) minus the squashing's log-Jacobian (:146-149)
      const float diff = u - mean;
      lp += -(diff * diff) / (2 * sigma * sigma) - ls - half_log_2pi;
      lp -= std::log(scale(d) * (1 - t * t) + 1e-6f);
    }
    logp(0, b) = lp;
  }
}

void SquashedGaussian::Backward(const Eigen::Ref<const Matf>& head,
                                const Eigen::Ref<const Matf>& xi,
                                const Eigen::Ref<const Matf>& log_std,
                                const Eigen::Ref<const Matf>& y,
                                const Eigen::Ref<const Matf>& daction,
                                const Eigen::Ref<const Matf>& dlogp, Eigen::Ref<Matf> dhead) const {
  const int a_dim = static_cast<int>(xi.rows());
  for (Eigen::Index b = 0; b < xi.cols(); ++b) {
    const float g_logp = dlogp(0, b);
    for (int d = 0; d < a_dim; ++d) {
      const float t = y(d, b), s = scale(d);
      const float jac = s * (1 - t * t);  // da/du
      // d/du of -log(s (1 - tanh²u) + 1e-6) = 2 s y (1 - y²) / (s (1 - y²) + 1e-6)
      const float du = daction(d, b) * jac + g_logp * (2 * s * t * (1 - t * t)) / (jac + 1e-6f);
      const float sigma_xi = std::exp(log_std(d, b)) * xi(d, b);  // du/dlog_std
      const float dls = du * sigma_xi - g_logp;
      const float tr = std::tanh(head(a_dim + d, b));
      dhead(d, b) = du;
      dhead(a_dim + d, b) = dls * 0.5f * (hi - lo) * (1 - tr * tr);
    }
  }
}

void SquashedGaussian::Mode(const Eigen::Ref<const Matf>& head, Eigen::Ref<Matf> action) const {
  for (Eigen::Index b = 0; b < head.cols(); ++b) {
    for (Eigen::Index d = 0; d < action.rows(); ++d) {
      action(d, b) = std::tanh(head(d, b)) * scale(d) + bias(d);
    }
  }
}

// --- SacAgent

SacAgent::SacAgent(const SacSettings& settings, const core::Spaces& spaces, uint64_t seed)
    : s_(settings),
      space_(spaces.action),
      obs_dim_(spaces.obs_size()),
      action_dim_(CheckedActionDim(spaces)),
      target_entropy_(-static_cast<double>(action_dim_)),
      init_rng_(core::Rng::Derive(seed, "init")),
      rng_(core::Rng::Derive(seed, "agent")),
      trunk_(Sizes(obs_dim_, settings.hidden, 0), nn::ActivationKind::kRelu,
             /*activate_last=*/true),
      head_(trunk_.out_size(), 2 * action_dim_),
      q1_(Sizes(obs_dim_ + action_dim_, settings.hidden, 1), nn::ActivationKind::kRelu, false),
      q2_(Sizes(obs_dim_ + action_dim_, settings.hidden, 1), nn::ActivationKind::kRelu, false),
      q1_target_(Sizes(obs_dim_ + action_dim_, settings.hidden, 1), nn::ActivationKind::kRelu,
                 false),
      q2_target_(Sizes(obs_dim_ + action_dim_, settings.hidden, 1), nn::ActivationKind::kRelu,
                 false),
      actor_params_(ParamsOf({&trunk_}, &head_)),
      q_params_(ParamsOf({&q1_, &q2_})),
      target_params_(ParamsOf({&q1_target_, &q2_target_})),
      log_alpha_(Eigen::VectorXf::Zero(1)),
      log_alpha_grad_(Eigen::VectorXf::Zero(1)),
      alpha_(settings.autotune ? 1.0 : settings.alpha),
      actor_opt_(actor_params_, AdamOf(settings.policy_lr, settings.adam_eps)),
      q_opt_(q_params_, AdamOf(settings.q_lr, settings.adam_eps)),
      alpha_opt_({nn::ViewOf<float>(log_alpha_, log_alpha_grad_)},
                 AdamOf(settings.q_lr, settings.adam_eps)) {
  nn::ConfigureEigenForReproducibility();
  if (s_.log_std_min > s_.log_std_max) {
    throw core::UsageError("sac: log_std_min must not exceed log_std_max");
  }
  // construction order of sac_continuous_action.py:192-198: actor, qf1, qf2; targets are copies
  TorchDefaultInit(trunk_, init_rng_);
  TorchDefaultInit(head_, init_rng_);
  TorchDefaultInit(q1_, init_rng_);
  TorchDefaultInit(q2_, init_rng_);
  nn::CopyParamValues(q_params_, target_params_);

  squash_.lo = static_cast<float>(s_.log_std_min);
  squash_.hi = static_cast<float>(s_.log_std_max);
  squash_.scale.resize(action_dim_);
  squash_.bias.resize(action_dim_);
  for (int d = 0; d < action_dim_; ++d) {
    squash_.scale(d) = static_cast<float>((space_.high[d] - space_.low[d]) / 2.0);
    squash_.bias(d) = static_cast<float>((space_.high[d] + space_.low[d]) / 2.0);
  }

  const int b = s_.batch_size, a = action_dim_;
  rows_.resize(b);
  obs_.resize(obs_dim_, b);
  next_obs_.resize(obs_dim_, b);
  actions_.resize(a, b);
  rewards_.resize(1, b);
  not_done_.resize(1, b);
  q_in_.resize(obs_dim_ + a, b);
  target_.resize(1, b);
  dq_.resize(1, b);
  xi_.resize(a, b);
  log_std_.resize(a, b);
  y_.resize(a, b);
  pi_.resize(a, b);
  logp_.resize(1, b);
  dlogp_.resize(1, b);
  dhead_.resize(2 * a, b);
  dpi_.resize(a, b);
  act_obs_.resize(obs_dim_);
  for (int i = 0; i < trunk_.num_layers(); ++i) act_h_.emplace_back(trunk_.layer(i).out());
  act_head_.resize(2 * a);
  act_xi_.resize(a, 1);
  act_log_std_.resize(a, 1);
  act_y_.resize(a, 1);
  act_a_.resize(a, 1);
  act_logp_.resize(1, 1);
}

DataSchedule SacAgent::schedule() const {
  return {s_.steps_per_iteration,
          {replay::Capacity::Kind::kSteps, s_.replay_steps},
          /*train_every=*/1};
}

void SacAgent::ActHead(std::span<const double> obs) {
  for (int i = 0; i < obs_dim_; ++i) act_obs_(i) = static_cast<float>(obs[i]);
  const Eigen::VectorXf* x = &act_obs_;
  for (int i = 0; i < trunk_.num_layers(); ++i) {
    act_h_[i].noalias() = trunk_.layer(i).w() * *x;
    act_h_[i] = (act_h_[i] + trunk_.layer(i).b()).cwiseMax(0.0f);
    x = &act_h_[i];
  }
  act_head_.noalias() = head_.w() * *x;
  act_head_ += head_.b();
}

void SacAgent::Act(std::span<const double> obs, ActMode mode, std::span<double> action,
                   std::span<float> dist_params) {
  ActHead(obs);
  const int a = action_dim_;
  const Eigen::Map<const Matf> head(act_head_.data(), 2 * a, 1);
  for (int d = 0; d < a; ++d) {
    dist_params[d] = head(d, 0);
    dist_params[a + d] =
        squash_.lo + 0.5f * (squash_.hi - squash_.lo) * (std::tanh(head(a + d, 0)) + 1.0f);
  }
  if (mode == ActMode::kDeterministic) {
    squash_.Mode(head, act_a_);
  } else if (acts_++ < s_.learning_starts) {
    // uniform random actions before learning starts (sac_continuous_action.py:226-227)
    for (int d = 0; d < a; ++d) act_a_(d, 0) = float(rng_.Uniform(space_.low[d], space_.high[d]));
  } else {
    for (int d = 0; d < a; ++d) act_xi_(d, 0) = static_cast<float>(rng_.Normal());
    squash_.Forward(head, act_xi_, act_log_std_, act_y_, act_a_, act_logp_);
  }
  for (int d = 0; d < a; ++d) action[d] = act_a_(d, 0);
}

const Matf& SacAgent::ActorHead(const Eigen::Ref<const Matf>& obs) {
  return head_.Forward(trunk_.Forward(obs));
}

void SacAgent::SamplePolicy(const Eigen::Ref<const Matf>& obs) {
  const Matf& head = ActorHead(obs);
  for (Eigen::Index b = 0; b < xi_.cols(); ++b) {
    for (Eigen::Index d = 0; d < xi_.rows(); ++d) xi_(d, b) = static_cast<float>(rng_.Normal());
  }
  squash_.Forward(head, xi_, log_std_, y_, pi_, logp_);
}

void SacAgent::SampleBatch(const replay::ReplayBuffer& buffer) {
  const int64_t n = buffer.size();
  for (int i = 0; i < s_.batch_size; ++i) {
    // uniform over the transitions held (with replacement, as cleanrl_utils' ReplayBuffer); the
    // newest step of the open episode continues to the open tail
    int64_t r = 0;
    do {
      r = static_cast<int64_t>(rng_.UniformInt(static_cast<uint64_t>(n)));
    } while (!buffer.has_action(r) ||
             !(buffer.has_next_row(r) || buffer.terminated(r) || buffer.has_open_tail()));
    rows_[i] = r;
    const float* next = buffer.has_next_row(r) ? buffer.obs(r + 1)
                        : buffer.terminated(r) ? buffer.obs(r)
                                               : buffer.open_tail();
    for (int d = 0; d < obs_dim_; ++d) {
      obs_(d, i) = buffer.obs(r)[d];
      next_obs_(d, i) = next[d];
    }
    for (int d = 0; d < action_dim_; ++d) actions_(d, i) = buffer.action(r)[d];
    rewards_(0, i) = buffer.reward(r);
    // done is the termination only: a truncated step bootstraps from its final observation
    // (sac_continuous_action.py:245-249, handle_timeout_termination=False)
    not_done_(0, i) = buffer.terminated(r) ? 0.0f : 1.0f;
  }
}

void SacAgent::QStep() {
  const int b = s_.batch_size;
  const float alpha = static_cast<float>(alpha_), gamma = static_cast<float>(s_.gamma);
  // soft target at the next states with the current policy (:257-262)
  SamplePolicy(next_obs_);
  q_in_.topRows(obs_dim_) = next_obs_;
  q_in_.bottomRows(action_dim_) = pi_;
  const Matf& t1 = q1_target_.Forward(q_in_);
  const Matf& t2 = q2_target_.Forward(q_in_);
  for (int i = 0; i < b; ++i) {
    const float soft = std::min(t1(0, i), t2(0, i)) - alpha * logp_(0, i);
    target_(0, i) = rewards_(0, i) + not_done_(0, i) * gamma * soft;
  }
  // both Q networks regress on it; qf_loss = mse(q1) + mse(q2) (:264-273)
  q_in_.topRows(obs_dim_) = obs_;
  q_in_.bottomRows(action_dim_) = actions_;
  double loss = 0, value = 0;
  for (nn::Mlp<float>* q : {&q1_, &q2_}) {
    const Matf& v = q->Forward(q_in_);
    for (int i = 0; i < b; ++i) {
      const float err = v(0, i) - target_(0, i);
      dq_(0, i) = 2.0f * err / float(b);
      loss += double(err) * err / b;
      value += v(0, i) / (2.0 * b);
    }
    q->Backward(q_in_, dq_, /*need_dx=*/false);
  }
  q_opt_.Step();
  sums_.q_loss += loss;
  sums_.q_value += value;
}

void SacAgent::ActorStep() {
  const int b = s_.batch_size;
  const float alpha = static_cast<float>(alpha_);
  // actor_loss = mean(alpha log π - min(Q1, Q2)) on reparameterized actions (:279-287)
  SamplePolicy(obs_);
  q_in_.topRows(obs_dim_) = obs_;
  q_in_.bottomRows(action_dim_) = pi_;
  const Matf& v1 = q1_.Forward(q_in_);
  const Matf& v2 = q2_.Forward(q_in_);
  double loss = 0, logp = 0;
  // dL/dQ of the smaller of the two; torch.min splits the gradient evenly on a tie
  for (int i = 0; i < b; ++i) {
    const float m = std::min(v1(0, i), v2(0, i));
    loss += (double(alpha) * logp_(0, i) - m) / b;
    logp += logp_(0, i) / double(b);
    dlogp_(0, i) = alpha / float(b);
  }
  for (int k = 0; k < 2; ++k) {
    nn::Mlp<float>& q = k == 0 ? q1_ : q2_;
    for (int i = 0; i < b; ++i) {
      const float mine = k == 0 ? v1(0, i) : v2(0, i), other = k == 0 ? v2(0, i) : v1(0, i);
      const float share = mine < other ? 1.0f : mine == other ? 0.5f : 0.0f;
      dq_(0, i) = -share / float(b);
    }
    const Matf& dx = q.Backward(q_in_, dq_, /*need_dx=*/true);
    if (k == 0) {
      dpi_ = dx.bottomRows(action_dim_);
    } else {
      dpi_ += dx.bottomRows(action_dim_);
    }
  }
  squash_.Backward(head_.output(), xi_, log_std_, y_, dpi_, dlogp_, dhead_);
  const Matf& dfeatures = head_.Backward(trunk_.output(), dhead_, /*need_dx=*/true);
  trunk_.Backward(obs_, dfeatures, /*need_dx=*/false);
  actor_opt_.Step();
  sums_.actor_loss += loss;
  sums_.logp += logp;
  sums_.actor_updates += 1;
}

void SacAgent::TemperatureStep() {
  // alpha_loss = mean(-exp(log_alpha) (log π + target_entropy)) with a fresh sample from the
  // updated actor (:290-297); its gradient in log_alpha is the same expression
  SamplePolicy(obs_);
  double mean = 0;
  for (int i = 0; i < s_.batch_size; ++i) mean += (logp_(0, i) + target_entropy_) / s_.batch_size;
  const float e = std::exp(log_alpha_(0));
  last_alpha_grad_ = -double(e) * mean;
  log_alpha_grad_(0) = static_cast<float>(last_alpha_grad_);
  alpha_opt_.Step();
  alpha_ = std::exp(log_alpha_(0));
  sums_.alpha_loss += last_alpha_grad_;
}

void SacAgent::PolyakUpdate() {
  // target ← τ θ + (1 - τ) target (:300-304)
  const float tau = static_cast<float>(s_.tau), keep = static_cast<float>(1.0 - s_.tau);
  for (size_t i = 0; i < q_params_.size(); ++i) {
    auto target = target_params_[i].Value();
    target = tau * q_params_[i].Value() + keep * target;
  }
}

void SacAgent::Update(const replay::ReplayBuffer& buffer, int64_t global_step) {
  SampleBatch(buffer);
  QStep();
  // delayed actor updates, as many as were skipped (:275-297)
  if (global_step % s_.policy_frequency == 0) {
    for (int k = 0; k < s_.policy_frequency; ++k) {
      ActorStep();
      if (s_.autotune) TemperatureStep();
    }
  }
  if (global_step % s_.target_network_frequency == 0) PolyakUpdate();
  sums_.updates += 1;
}

void SacAgent::TrainStep(replay::ReplayBuffer& buffer, int64_t env_steps) {
  // CleanRL trains after the step of index global_step once global_step > learning_starts
  // (sac_continuous_action.py:255)
  const int64_t global_step = env_steps - 1;
  if (global_step > s_.learning_starts) Update(buffer, global_step);
}

IterationStats SacAgent::Train(replay::ReplayBuffer& buffer, int /*iteration*/) {
  const double n = std::max(1.0, sums_.updates), na = std::max(1.0, sums_.actor_updates);
  IterationStats stats = {{"updates", sums_.updates},
                          {"q_loss", sums_.q_loss / n},
                          {"mean_q", sums_.q_value / n},
                          {"actor_loss", sums_.actor_loss / na},
                          {"policy_entropy", -sums_.logp / na},
                          {"alpha", alpha_},
                          {"alpha_loss_grad", sums_.alpha_loss / na},
                          {"replay_steps", static_cast<double>(buffer.num_steps())}};
  sums_ = Sums{};
  return stats;
}

void SacAgent::Save(core::Writer& out) const {
  out.Tag("sac_agent");
  out.I64(acts_);
  rng_.Save(out);
  nn::SaveParams(out, actor_params_);
  nn::SaveParams(out, q_params_);
  nn::SaveParams(out, target_params_);
  out.F64(log_alpha_(0));
  out.F64(alpha_);
  actor_opt_.Save(out);
  q_opt_.Save(out);
  alpha_opt_.Save(out);
  for (double v : {sums_.updates, sums_.actor_updates, sums_.q_loss, sums_.q_value,
                   sums_.actor_loss, sums_.alpha_loss, sums_.logp}) {
    out.F64(v);
  }
}

void SacAgent::Load(core::Reader& in) {
  in.Tag("sac_agent");
  acts_ = in.I64();
  rng_.Load(in);
  nn::LoadParams(in, actor_params_);
  nn::LoadParams(in, q_params_);
  nn::LoadParams(in, target_params_);
  log_alpha_(0) = static_cast<float>(in.F64());
  alpha_ = in.F64();
  actor_opt_.Load(in);
  q_opt_.Load(in);
  alpha_opt_.Load(in);
  for (double* v : {&sums_.updates, &sums_.actor_updates, &sums_.q_loss, &sums_.q_value,
                    &sums_.actor_loss, &sums_.alpha_loss, &sums_.logp}) {
    *v = in.F64();
  }
}

uint64_t SacAgent::ParameterHash() const {
  return core::Hasher()
      .Add(nn::HashParams(actor_params_))
      .Add(nn::HashParams(q_params_))
      .Add(nn::HashParams(target_params_))
      .Add(static_cast<uint64_t>(std::bit_cast<uint32_t>(log_alpha_(0))))
      .Digest();
}

bool SacAgent::ParametersFinite() const {
  return nn::ParamsFinite(actor_params_) && nn::ParamsFinite(q_params_) &&
         nn::ParamsFinite(target_params_) && std::isfinite(log_alpha_(0));
}

}  // namespace qwr::algorithms::sac
