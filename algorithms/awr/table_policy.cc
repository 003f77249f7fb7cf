#include "algorithms/awr/table_policy.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/hash.h"

namespace qwr::algorithms::awr {
namespace {

// log softmax of `logits` at `a`, and the entropy of the softmax
double LogProb(std::span<const float> logits, int a) {
  const double top = *std::max_element(logits.begin(), logits.end());
  double z = 0;
  for (float l : logits) z += std::exp(double(l) - top);
  return double(logits[a]) - top - std::log(z);
}

double Entropy(std::span<const float> logits) {
  double h = 0;
  for (size_t a = 0; a < logits.size(); ++a) {
    const double lp = LogProb(logits, static_cast<int>(a));
    h -= std::exp(lp) * lp;
  }
  return h;
}

int Mode(std::span<const float> logits) {
  int best = 0;
  for (int k = 1; k < static_cast<int>(logits.size()); ++k)
    best = logits[k] > logits[best] ? k : best;
  return best;
}

}  // namespace

TablePolicy::TablePolicy(int obs_size, int actions) : obs_size_(obs_size), actions_(actions) {}

std::string TablePolicy::Key(std::span<const float> obs) const {
  return std::string(reinterpret_cast<const char*>(obs.data()), obs.size() * sizeof(float));
}

void TablePolicy::Fit(const replay::ReplayBuffer& buffer, std::span<const double> weights,
                      const ObsNormalizer& normalizer) {
  keys_.clear();
  norm_.clear();
  logits_.clear();
  index_.clear();
  // W(s, a): rows in buffer order, so the table's row order is deterministic
  std::vector<double> w;
  for (int64_t r = 0; r < buffer.size(); ++r) {
    if (!buffer.has_action(r)) continue;
    const std::string key = Key({buffer.obs(r), static_cast<size_t>(obs_size_)});
    auto [it, inserted] = index_.try_emplace(key, size());
    if (inserted) {
      keys_.push_back(key);
      w.resize(w.size() + actions_, 0.0);
    }
    const int a = static_cast<int>(buffer.action(r)[0]);
    if (a < 0 || a >= actions_) throw std::logic_error("table policy: action out of range");
    w[it->second * actions_ + a] += weights[r];
  }
  // the weighted frequency per observation with the prior's pseudo-weight spread evenly
  logits_.resize(w.size());
  for (int64_t s = 0; s < size(); ++s) {
    double total = kPriorWeight;
    for (int a = 0; a < actions_; ++a) total += w[s * actions_ + a];
    for (int a = 0; a < actions_; ++a) {
      const double p = (w[s * actions_ + a] + kPriorWeight / actions_) / total;
      logits_[s * actions_ + a] = static_cast<float>(std::log(p));
    }
  }
  // normalized coordinates for the nearest-neighbour search
  norm_.resize(static_cast<size_t>(size()) * obs_size_);
  std::vector<double> raw(obs_size_);
  Matf column(obs_size_, 1);
  for (int64_t s = 0; s < size(); ++s) {
    const float* x = reinterpret_cast<const float*>(keys_[s].data());
    for (int i = 0; i < obs_size_; ++i) raw[i] = x[i];
    normalizer.One(raw, column);
    for (int i = 0; i < obs_size_; ++i) norm_[s * obs_size_ + i] = column(i, 0);
  }
}

int64_t TablePolicy::Nearest(const Eigen::Ref<const Matf>& obs_norm) const {
  int64_t best = 0;
  float best_d = std::numeric_limits<float>::infinity();
  for (int64_t s = 0; s < size(); ++s) {
    float d = 0;
    for (int i = 0; i < obs_size_; ++i) {
      const float diff = norm_[s * obs_size_ + i] - obs_norm(i, 0);
      d += diff * diff;
    }
    if (d < best_d) best_d = d, best = s;  // ties: the oldest row
  }
  return best;
}

void TablePolicy::Logits(std::span<const float> obs, const Eigen::Ref<const Matf>& obs_norm,
                         std::span<float> logits) const {
  if (keys_.empty()) {
    std::fill(logits.begin(), logits.end(), 0.0f);
    return;
  }
  const auto it = index_.find(Key(obs));
  const int64_t s = it != index_.end() ? it->second : Nearest(obs_norm);
  std::copy_n(logits_.begin() + s * actions_, actions_, logits.begin());
}

void TablePolicy::Act(std::span<const double> obs, const Eigen::Ref<const Matf>& obs_norm,
                      ActMode mode, core::Rng& rng, std::span<double> action,
                      std::span<float> dist) const {
  // the buffer stores observations as floats: the same cast finds the same row
  std::vector<float> x(obs.begin(), obs.end());
  Logits(x, obs_norm, dist);
  const std::span<const float> logits(dist.data(), static_cast<size_t>(actions_));
  if (mode == ActMode::kDeterministic) {
    action[0] = Mode(logits);
    return;
  }
  const double top = *std::max_element(logits.begin(), logits.end());
  std::vector<double> probs(actions_);
  for (int a = 0; a < actions_; ++a) probs[a] = std::exp(double(logits[a]) - top);
  action[0] = rng.Categorical(probs);
}

Actor::BufferFit TablePolicy::FitOnBuffer(const replay::ReplayBuffer& buffer,
                                          std::span<const int64_t> rows) const {
  Actor::BufferFit fit;
  if (rows.empty()) return fit;
  std::vector<float> logits(actions_);
  Matf unused(obs_size_, 1);
  double agree = 0, logprob = 0, entropy = 0;
  for (const int64_t r : rows) {
    const std::span<const float> x(buffer.obs(r), static_cast<size_t>(obs_size_));
    const auto it = index_.find(Key(x));
    if (it == index_.end()) {
      // a buffer row not in the table (no Fit since it was added): the uniform policy
      std::fill(logits.begin(), logits.end(), 0.0f);
    } else {
      std::copy_n(logits_.begin() + it->second * actions_, actions_, logits.begin());
    }
    const int a = static_cast<int>(buffer.action(r)[0]);
    agree += Mode(logits) == a;
    logprob += LogProb(logits, a);
    entropy += Entropy(logits);
  }
  const double n = static_cast<double>(rows.size());
  fit.agreement = agree / n;
  fit.logprob = logprob / n;
  fit.entropy = entropy / n;
  return fit;
}

void TablePolicy::Save(core::Writer& out) const {
  out.Tag("table_policy");
  out.U64(keys_.size());
  for (const std::string& k : keys_) out.Str(k);
  out.Vec(norm_);
  out.Vec(logits_);
}

void TablePolicy::Load(core::Reader& in) {
  in.Tag("table_policy");
  const uint64_t n = in.U64();
  keys_.clear();
  index_.clear();
  for (uint64_t s = 0; s < n; ++s) {
    keys_.push_back(in.Str());
    if (keys_.back().size() != obs_size_ * sizeof(float)) in.Fail("table policy: bad key size");
    index_.emplace(keys_.back(), static_cast<int64_t>(s));
  }
  norm_ = in.Vec<float>();
  logits_ = in.Vec<float>();
  if (norm_.size() != n * obs_size_ || logits_.size() != n * actions_) {
    in.Fail("table policy: table sizes do not match its " + std::to_string(n) + " rows");
  }
}

uint64_t TablePolicy::ParameterHash() const {
  core::Hasher h;
  h.Add(static_cast<uint64_t>(keys_.size()));
  for (const std::string& k : keys_) h.Add(k);
  h.Add(std::string_view(reinterpret_cast<const char*>(logits_.data()),
                         logits_.size() * sizeof(float)));
  return h.Digest();
}

bool TablePolicy::ParametersFinite() const {
  return std::all_of(logits_.begin(), logits_.end(), [](float v) { return std::isfinite(v); });
}

void AppendTableFitStats(IterationStats& stats, const replay::ReplayBuffer& buffer,
                         const TablePolicy& table) {
  // the rows of AppendFitStats (algorithms/actor.cc): an even stride, at most about 2000
  std::vector<int64_t> rows;
  const int64_t stride = std::max<int64_t>(1, buffer.size() / 2000);
  for (int64_t r = 0; r < buffer.size(); r += stride) {
    if (buffer.has_action(r)) rows.push_back(r);
  }
  const Actor::BufferFit fit = table.FitOnBuffer(buffer, rows);
  stats.emplace_back("policy_entropy", fit.entropy);
  stats.emplace_back("buffer_action_logprob", fit.logprob);
  stats.emplace_back("buffer_action_agreement", fit.agreement);
}

}  // namespace qwr::algorithms::awr
