#include "harness/cost.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>

#include "db/store.h"

namespace qwr::harness {

double DefaultSecondsPerIteration(const std::string& algo, const std::string& preset) {
  // wall seconds per iteration of the paper presets on Hopper with one free core, rounded up:
  // QWR from the campaign's own runs (43-45 s), AWR trax and matched from docs/results.md's cost
  // table, SAC, PPO and AWR-Peng from the imported shards' cpu_seconds (5.6, 0.19, 0.45 s)
  if (algo == "qwr" && preset == "paper") return 45;
  if (algo == "awr" && preset == "trax") return 21;
  if (algo == "awr" && preset == "matched") return 10;
  if (algo == "awr" && preset == "peng") return 1;
  if (algo == "sac" && preset == "cleanrl") return 6;
  if (algo == "ppo" && preset == "cleanrl") return 0.5;
  if (algo == "random") return 0.2;
  return kDefaultSecondsPerIteration;
}

int64_t StepsPerIteration(const std::string& settings) {
  int64_t per = 1000;
  size_t pos = 0;
  const std::string key = "steps_per_iteration=";
  while (pos < settings.size()) {
    const size_t end = std::min(settings.find('\n', pos), settings.size());
    if (settings.compare(pos, key.size(), key) == 0) {
      per = std::max<int64_t>(1, std::stoll(settings.substr(pos + key.size(), end - pos)));
    }
    pos = end + 1;
  }
  return per;
}

int64_t IterationsFor(const std::string& settings, int64_t budget) {
  const int64_t per = StepsPerIteration(settings);
  // rounded up without budget + per - 1, which overflows for budgets near 2^63
  return budget / per + (budget % per > 0 ? 1 : 0);
}

CostModel CostModel::FromDatabases(const std::vector<std::string>& paths, const std::string& host) {
  CostModel model;
  model.host_ = host;
  for (const std::string& path : paths) {
    if (!std::filesystem::exists(path)) continue;
    db::StoreOptions read_only;
    read_only.read_only = true;
    db::Store store = db::Store::Open(path, read_only);
    for (const db::RunRecord& run : store.Runs()) {
      if (run.provenance.find("host=" + host + "\n") == std::string::npos) continue;
      const std::vector<db::IterationRow> rows = store.Iterations(run.run_id);
      for (size_t i = 1; i < rows.size(); ++i) {
        if (rows[i].iteration != rows[i - 1].iteration + 1) continue;
        const double seconds = rows[i].wall_seconds - rows[i - 1].wall_seconds;
        if (seconds > 0) model.Add(run.label, run.env, rows[i].recorded, seconds);
      }
    }
  }
  return model;
}

void CostModel::Add(const std::string& label, const std::string& env, double recorded,
                    double seconds) {
  samples_[{label, env}].emplace_back(recorded, seconds);
}

CostEstimate CostModel::PerIteration(const std::string& label, const std::string& env,
                                     const std::string& algo, const std::string& preset) const {
  const auto it = samples_.find({label, env});
  if (it == samples_.end() || it->second.empty()) {
    return {DefaultSecondsPerIteration(algo, preset),
            fmt::format("default for {} {}", algo, preset.empty() ? "(defaults)" : preset)};
  }
  std::vector<std::pair<double, double>> recent = it->second;
  std::sort(recent.begin(), recent.end());
  const size_t n = std::min<size_t>(recent.size(), kRecentIterations);
  double sum = 0;
  for (size_t i = recent.size() - n; i < recent.size(); ++i) sum += recent[i].second;
  return {sum / static_cast<double>(n), fmt::format("measured: last {} iterations{}", n,
                                                    host_.empty() ? "" : " on host " + host_)};
}

}  // namespace qwr::harness
