#include "reports/configuration.h"

#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <set>
#include <sstream>
#include <tuple>

#include "core/hash.h"
#include "core/strings.h"

namespace qwr::reports {
namespace {

// a suffix longer than this names the configuration by its id instead
constexpr size_t kMaxSuffix = 48;

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!line.empty()) out.push_back(line);
  }
  return out;
}

}  // namespace

std::string ConfigurationKey(const ReportRun& run) {
  return run.algo + '\n' + run.env + '\n' + run.settings;
}

std::string ConfigurationId(const ReportRun& run) {
  return core::Hex64(core::Hash64(ConfigurationKey(run))).substr(0, 8);
}

std::vector<ConfigurationSplit> SplitConfigurations(std::vector<ReportRun>& runs) {
  using Group = std::tuple<std::string, std::string, std::string>;  // suite, env, label
  std::map<Group, std::map<std::string, std::vector<ReportRun*>>> groups;
  std::vector<Group> order;
  for (ReportRun& r : runs) {
    r.config = ConfigurationId(r);
    const Group g{r.suite, r.env, LabelOf(r)};
    if (!groups.count(g)) order.push_back(g);
    groups[g][ConfigurationKey(r)].push_back(&r);
  }
  std::vector<ConfigurationSplit> splits;
  for (const Group& g : order) {
    const auto& configs = groups[g];
    if (configs.size() < 2) continue;
    ConfigurationSplit split;
    std::tie(split.suite, split.env, split.label) = g;
    // the preferred configuration: the most runs created by a sweep, then the most runs
    // (ties: the configuration that appears first in the data)
    std::vector<const std::vector<ReportRun*>*> by_appearance;
    for (const auto& [key, members] : configs) by_appearance.push_back(&members);
    std::sort(by_appearance.begin(), by_appearance.end(),
              [](const auto* a, const auto* b) { return a->front() < b->front(); });
    const std::vector<ReportRun*>* preferred = nullptr;
    size_t best_sweep = 0;
    for (const std::vector<ReportRun*>* m : by_appearance) {
      const std::vector<ReportRun*>& members = *m;
      size_t from_sweep = 0;
      for (const ReportRun* r : members) from_sweep += r->sweep.empty() ? 0 : 1;
      if (preferred == nullptr || from_sweep > best_sweep ||
          (from_sweep == best_sweep && members.size() > preferred->size())) {
        preferred = &members;
        best_sweep = from_sweep;
      }
    }
    // a configuration's suffix: its lines (and algo) that the preferred one lacks; the
    // preferred one's: its lines whose setting another configuration sets differently
    auto lines_of = [](const ReportRun& r) {
      std::vector<std::string> lines = Lines(r.settings);
      lines.insert(lines.begin(), "algo=" + r.algo);
      return lines;
    };
    const std::vector<std::string> reference = lines_of(*preferred->front());
    const std::set<std::string> reference_set(reference.begin(), reference.end());
    std::set<std::string> differ_elsewhere;
    for (const auto& [key, members] : configs) {
      const std::vector<std::string> lines = lines_of(*members.front());
      const std::set<std::string> own(lines.begin(), lines.end());
      for (const std::string& l : reference) {
        if (!own.count(l)) differ_elsewhere.insert(l);
      }
    }
    for (const auto& [key, members] : configs) {
      std::vector<std::string> differing;
      if (&members == preferred) {
        for (const std::string& l : reference) {
          if (differ_elsewhere.count(l)) differing.push_back(l);
        }
      } else {
        for (const std::string& l : lines_of(*members.front())) {
          if (!reference_set.count(l)) differing.push_back(l);
        }
      }
      std::string suffix = core::Join(differing, ", ");
      if (suffix.empty() || suffix.size() > kMaxSuffix) {
        suffix = "config " + members.front()->config;
      }
      const std::string label = fmt::format("{} {{{}}}", split.label, suffix);
      for (ReportRun* r : members) {
        if (r->base_label.empty()) r->base_label = split.label;
        r->label = label;
      }
      if (&members == preferred) split.preferred = label;
      split.labels.push_back(label);
      split.runs.push_back(static_cast<int>(members.size()));
    }
    std::vector<std::string> parts;
    for (size_t i = 0; i < split.labels.size(); ++i) {
      parts.push_back(fmt::format("{} ({} runs)", split.labels[i], split.runs[i]));
    }
    split.warning = fmt::format(
        "The label {} on {} holds {} configurations (run ids that differ by more than the seed): "
        "{}. They are reported as separate rows, never pooled as seeds; the paper table uses {}.",
        split.label, split.env, configs.size(), core::Join(parts, ", "), split.preferred);
    splits.push_back(std::move(split));
  }
  return splits;
}

}  // namespace qwr::reports
