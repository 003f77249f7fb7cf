#include "algorithms/actor.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "algorithms/nn/distributions.h"
#include "core/hash.h"

namespace qwr::algorithms {

nn::BodySpec MakeBody(const std::vector<int>& obs_shape, const std::vector<int>& hidden) {
  if (obs_shape.size() == 3) {
    // MinAtar's network (Young & Tian 2019): conv 16 3x3 stride 1 -> ReLU -> Dense -> ReLU
    nn::BodySpec spec;
    spec.obs_shape = obs_shape;
    spec.convs = {nn::ConvSpec{/*filters=*/16, /*kernel=*/3, /*stride=*/1}};
    spec.hidden = hidden;
    return spec;
  }
  int size = 1;
  for (int d : obs_shape) size *= d;
  return nn::BodySpec::Mlp(size, hidden);
}

// --- ObsNormalizer

ObsNormalizer::ObsNormalizer(const core::Spaces& spaces, const ObsNormSettings& settings)
    : settings_(settings),
      identity_(settings.mode == ObsNorm::kNone ||
                (settings.mode == ObsNorm::kAuto && spaces.obs_shape.size() == 3)),
      stats_(spaces.obs_size(), settings.samples),
      one_(spaces.obs_size()) {
  Refresh();
}

void ObsNormalizer::Refresh() {
  const int n = stats_.dim();
  mean_.resize(n);
  inv_scale_.resize(n);
  for (int i = 0; i < n; ++i) {
    mean_[i] = identity_ ? 0.0f : static_cast<float>(stats_.mean(i));
    // trax's normalization (x - mean) / (std + 1e-5) (normalization.py), with xbpeng's floor on
    // the std (util/normalizer.py:129): a dimension constant in the first iteration would
    // otherwise scale its later values by 1e5
    const double std = std::max(stats_.std(i), settings_.std_floor);
    inv_scale_[i] = identity_ ? 1.0f : static_cast<float>(1.0 / (std + 1e-5));
  }
}

void ObsNormalizer::Update(const replay::ReplayBuffer& buffer) {
  if (identity_ || stats_.frozen()) return;
  std::vector<double> obs(buffer.obs_size());
  for (int64_t row = buffer.first_row_of_iteration(); row < buffer.size(); ++row) {
    if (!buffer.has_action(row)) continue;
    const float* x = buffer.obs(row);
    for (int i = 0; i < buffer.obs_size(); ++i) obs[i] = x[i];
    stats_.Update(obs);
  }
  Refresh();
}

void ObsNormalizer::Normalize(const float* x, float* out, bool record) const {
  const int n = static_cast<int>(mean_.size());
  // the clip applies to normalized values: not to raw ones (identity, or no statistics yet)
  const bool normalized = !identity_ && stats_.count() > 0;
  const float clip = normalized ? static_cast<float>(settings_.clip) : 0.0f;
  float top = 0;
  int64_t clipped = 0;
  for (int i = 0; i < n; ++i) {
    const float v = (x[i] - mean_[i]) * inv_scale_[i];
    const float a = std::abs(v);
    top = std::max(top, a);
    if (clip > 0 && a > clip) {
      out[i] = v > 0 ? clip : -clip;
      ++clipped;
    } else {
      out[i] = v;
    }
  }
  if (!record) return;
  abs_max_ = std::max(abs_max_, double(top));
  clipped_ += clipped;
  seen_ += n;
}

void ObsNormalizer::Batch(const replay::ReplayBuffer& buffer, std::span<const int64_t> rows,
                          Eigen::Ref<Matf> out, bool record) const {
  for (size_t b = 0; b < rows.size(); ++b) Normalize(buffer.obs(rows[b]), &out(0, b), record);
}

void ObsNormalizer::One(std::span<const double> obs, Eigen::Ref<Matf> out, bool record) const {
  std::transform(obs.begin(), obs.end(), one_.begin(), [](double v) { return float(v); });
  Normalize(one_.data(), &out(0, 0), record);
}

void ObsNormalizer::TakeStats(IterationStats& stats) {
  stats.emplace_back("obs_norm_abs_max", abs_max_);
  stats.emplace_back("obs_clipped_fraction", seen_ ? double(clipped_) / double(seen_) : 0.0);
  abs_max_ = 0;
  clipped_ = seen_ = 0;
}

void ObsNormalizer::Save(core::Writer& out) const { stats_.Save(out); }

void ObsNormalizer::Load(core::Reader& in) {
  stats_.Load(in);
  Refresh();
}

// --- Optimizer

Optimizer Optimizer::Adam(nn::ParamList<float> params, double lr, double clip) {
  Optimizer o;
  nn::AdamOptions options;
  options.learning_rate = lr;
  options.clip_norm = clip;
  o.impl_ = std::make_unique<nn::Adam<float>>(std::move(params), options);
  return o;
}

Optimizer Optimizer::Sgd(nn::ParamList<float> params, double lr, double momentum, double clip) {
  Optimizer o;
  o.impl_ = std::make_unique<nn::Sgd<float>>(std::move(params), nn::SgdOptions{lr, momentum, clip});
  return o;
}

void Optimizer::Save(core::Writer& out) const {
  if (impl_) impl_->Save(out);
}

void Optimizer::Load(core::Reader& in) {
  if (impl_) impl_->Load(in);
}

// --- Actor

namespace {

nn::PolicySpec MakePolicySpec(const PolicySettings& s, const core::Spaces& spaces) {
  nn::PolicySpec spec;
  spec.body = s.arch == PolicyArch::kFourier ? nn::BodySpec::Mlp(s.fourier_features, {})
                                             : MakeBody(spaces.obs_shape, s.hidden);
  spec.out_size = spaces.action.discrete() ? spaces.action.n : spaces.action.size();
  spec.learned_log_std = s.learned_std && !spaces.action.discrete();
  // a memorizing policy has no state-independent part: its bias would learn the advantage-
  // weighted mean action and generalize it to every unseen state
  spec.head_bias = s.arch != PolicyArch::kFourier;
  spec.init_log_std = std::log(s.std);
  return spec;
}

}  // namespace

Actor::Actor(const PolicySettings& settings, const core::Spaces& spaces, core::Rng& init_rng)
    : settings_(settings),
      space_(spaces.action),
      discrete_(spaces.action.discrete()),
      action_rows_(spaces.action.size()),
      dist_size_(discrete_ ? spaces.action.n
                           : (settings.learned_std ? 2 : 1) * spaces.action.size()),
      policy_(MakePolicySpec(settings, spaces)) {
  // box-normalized actions: a = mid + half · u for the Gaussian's u (identity when off)
  normalize_actions_ = settings_.normalize_actions && !discrete_;
  a_mid_ = Eigen::VectorXf::Zero(action_rows_);
  a_half_ = Eigen::VectorXf::Ones(action_rows_);
  if (normalize_actions_) {
    for (int d = 0; d < action_rows_; ++d) {
      a_mid_[d] = static_cast<float>(0.5 * (space_.high[d] + space_.low[d]));
      a_half_[d] = static_cast<float>(0.5 * (space_.high[d] - space_.low[d]));
    }
  }
  if (settings_.arch == PolicyArch::kFourier) {
    // fixed random features: W ~ N(0, bandwidth²), b ~ U(0, 2π)
    const int f = settings_.fourier_features, d = spaces.obs_size();
    fourier_w_.resize(f, d);
    fourier_b_.resize(f);
    for (int j = 0; j < d; ++j) {
      for (int i = 0; i < f; ++i) {
        fourier_w_(i, j) = static_cast<float>(settings_.fourier_bandwidth * init_rng.Normal());
      }
    }
    for (int i = 0; i < f; ++i) {
      fourier_b_[i] = static_cast<float>(init_rng.Uniform(0, 2 * std::numbers::pi));
    }
  }
  policy_.Init(init_rng);
}

const Matf& Actor::Features(const Eigen::Ref<const Matf>& obs_norm) {
  if (settings_.arch == PolicyArch::kFourier) {
    features_.resize(fourier_w_.rows(), obs_norm.cols());
    features_.noalias() = fourier_w_ * obs_norm;
    const float scale = std::sqrt(2.0f / static_cast<float>(fourier_w_.rows()));
    features_ = ((features_.colwise() + fourier_b_).array().cos() * scale).matrix();
  } else {
    features_ = obs_norm;
  }
  return features_;
}

void Actor::Act(const Eigen::Ref<const Matf>& obs_norm, ActMode mode, core::Rng& rng,
                std::span<double> action, std::span<float> dist) {
  const Matf& out = policy_.Forward(Features(obs_norm));
  if (discrete_) {
    for (int k = 0; k < space_.n; ++k) dist[k] = out(k, 0);
    if (mode == ActMode::kDeterministic) {
      int best = 0;
      for (int k = 1; k < space_.n; ++k) best = out(k, 0) > out(best, 0) ? k : best;
      action[0] = best;
      return;
    }
    std::vector<double>& probs = probs_;
    probs.resize(space_.n);
    const double top = out.col(0).maxCoeff();
    for (int k = 0; k < space_.n; ++k) probs[k] = std::exp(double(out(k, 0)) - top);
    action[0] = rng.Categorical(probs);
    return;
  }
  const int a = action_rows_;
  for (int d = 0; d < a; ++d) {
    dist[d] = out(d, 0);
    if (settings_.learned_std) dist[a + d] = policy_.log_std()[d];
    const double mean = out(d, 0);
    const double u = mode == ActMode::kDeterministic
                         ? mean
                         : mean + std::exp(double(policy_.log_std()[d])) * rng.Normal();
    action[d] = a_mid_[d] + a_half_[d] * u;
  }
}

const Matf& Actor::PolicyUnits(const Eigen::Ref<const Matf>& actions) {
  policy_actions_ = actions;
  if (normalize_actions_) {
    policy_actions_ =
        ((policy_actions_.colwise() - a_mid_).array().colwise() / a_half_.array()).matrix();
  }
  return policy_actions_;
}

void Actor::SampleFromStored(const replay::ReplayBuffer& buffer, std::span<const int64_t> rows,
                             int n, bool enumerate, core::Rng& rng, Eigen::Ref<Matf> out,
                             Eigen::Ref<Matf> mu_probs) const {
  std::vector<double>& probs = probs_;
  probs.resize(discrete_ ? space_.n : 0);
  const double fixed_log_std = std::log(settings_.std);
  for (size_t i = 0; i < rows.size(); ++i) {
    const float* mu = buffer.dist(rows[i]);
    const int64_t col = static_cast<int64_t>(i) * n;
    if (discrete_) {
      const float top = *std::max_element(mu, mu + space_.n);
      double total = 0;
      for (int k = 0; k < space_.n; ++k) total += probs[k] = std::exp(double(mu[k]) - top);
      for (int j = 0; j < n; ++j) {
        // trax enumerates every action when n = |A|
        const int k = enumerate ? j : rng.Categorical(probs);
        out(0, col + j) = static_cast<float>(k);
        mu_probs(0, col + j) = enumerate ? static_cast<float>(probs[k] / total) : 1.0f / n;
      }
      continue;
    }
    for (int j = 0; j < n; ++j) {
      for (int d = 0; d < action_rows_; ++d) {
        const double log_std = settings_.learned_std ? mu[action_rows_ + d] : fixed_log_std;
        const double u = mu[d] + std::exp(log_std) * rng.Normal();
        out(d, col + j) = static_cast<float>(a_mid_[d] + a_half_[d] * u);
      }
      mu_probs(0, col + j) = 1.0f / n;
    }
  }
}

double Actor::Step(const Eigen::Ref<const Matf>& obs_norm, const Eigen::Ref<const Matf>& actions,
                   int n, const Eigen::Ref<const Matf>& coeffs, Optimizer& optimizer,
                   double mean_penalty) {
  const Matf& out = policy_.Forward(Features(obs_norm));
  // buffer and sampled actions are in env units; the Gaussian may live in normalized ones
  const Matf& policy_actions = PolicyUnits(actions);
  const Eigen::Index batch = out.cols(), rows = out.rows();
  // each state's distribution parameters, repeated for its n actions
  expanded_.resize(rows, batch * n);
  for (Eigen::Index i = 0; i < batch; ++i) {
    expanded_.middleCols(i * n, n).colwise() = out.col(i);
  }
  dexp_.resize(rows, batch * n);
  logp_.resize(1, batch * n);
  if (discrete_) {
    nn::Categorical<float>::LogProb(expanded_, policy_actions, logp_);
    nn::Categorical<float>::LogProbGrad(expanded_, policy_actions, coeffs, dexp_);
  } else {
    nn::DiagGaussian<float>::LogProb(expanded_, policy_.log_std(), policy_actions, logp_);
    dlog_std_.resize(rows);
    nn::DiagGaussian<float>::LogProbGrad(expanded_, policy_.log_std(), policy_actions, coeffs,
                                         dexp_, dlog_std_);
    if (settings_.learned_std) policy_.mutable_dlog_std() = -dlog_std_ / float(batch);
  }
  double loss = -coeffs.cwiseProduct(logp_).sum() / double(batch);
  // d(-J)/d(params) summed over each state's n actions
  grad_out_.resize(rows, batch);
  for (Eigen::Index i = 0; i < batch; ++i) {
    grad_out_.col(i) = -dexp_.middleCols(i * n, n).rowwise().sum() / float(batch);
  }
  if (mean_penalty > 0 && !discrete_) {
    // AWR's action-bound penalty: 0.5 Σ violation² of the mean outside the box (in normalized
    // units [-1, 1] when the actions are normalized, xbpeng awr_agent.py:168), batch mean
    for (Eigen::Index i = 0; i < batch; ++i) {
      for (Eigen::Index d = 0; d < rows; ++d) {
        const double m = out(d, i);
        const double high = normalize_actions_ ? 1.0 : space_.high[d];
        const double low = normalize_actions_ ? -1.0 : space_.low[d];
        const double v = m > high ? m - high : (m < low ? m - low : 0.0);
        loss += mean_penalty * 0.5 * v * v / double(batch);
        grad_out_(d, i) += static_cast<float>(mean_penalty * v / double(batch));
      }
    }
  }
  policy_.Backward(grad_out_);
  optimizer.Step();
  return loss;
}

Actor::BufferFit Actor::FitOnBuffer(const replay::ReplayBuffer& buffer,
                                    std::span<const int64_t> rows,
                                    const Eigen::Ref<const Matf>& obs_norm) {
  BufferFit fit;
  const Matf& out = policy_.Forward(Features(obs_norm));
  Matf actions(action_rows_, rows.size()), logp(1, rows.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    for (int d = 0; d < action_rows_; ++d) actions(d, i) = buffer.action(rows[i])[d];
  }
  if (discrete_) {
    Matf mode(1, rows.size()), entropy(1, rows.size());
    nn::Categorical<float>::Mode(out, mode);
    nn::Categorical<float>::LogProb(out, actions, logp);
    nn::Categorical<float>::Entropy(out, entropy);
    fit.agreement = (mode.array() == actions.array()).cast<double>().mean();
    fit.entropy = entropy.cast<double>().mean();
  } else {
    nn::DiagGaussian<float>::LogProb(out, policy_.log_std(), PolicyUnits(actions), logp);
    fit.agreement = std::nan("");
    fit.entropy = nn::DiagGaussian<float>::Entropy(policy_.log_std());
  }
  fit.logprob = logp.cast<double>().mean();
  return fit;
}

void Actor::Save(core::Writer& out) const {
  out.Tag("actor");
  policy_.Save(out);
}

void Actor::Load(core::Reader& in) {
  in.Tag("actor");
  policy_.Load(in);
}

uint64_t Actor::ParameterHash() const {
  return core::Hasher().Add(policy_.ParameterHash()).Digest();
}

void AppendFitStats(IterationStats& stats, const replay::ReplayBuffer& buffer,
                    const ObsNormalizer& normalizer, Actor& actor) {
  std::vector<int64_t> rows;
  const int64_t stride = std::max<int64_t>(1, buffer.size() / 2000);
  for (int64_t r = 0; r < buffer.size(); r += stride) {
    if (buffer.has_action(r)) rows.push_back(r);
  }
  Matf obs(buffer.obs_size(), rows.size());
  normalizer.Batch(buffer, rows, obs, /*record=*/false);
  const Actor::BufferFit fit = actor.FitOnBuffer(buffer, rows, obs);
  stats.emplace_back("policy_entropy", fit.entropy);
  stats.emplace_back("buffer_action_logprob", fit.logprob);
  if (actor.discrete()) {
    stats.emplace_back("buffer_action_agreement", fit.agreement);
  } else {
    stats.emplace_back("policy_log_std", actor.log_std_mean());
  }
}

}  // namespace qwr::algorithms
