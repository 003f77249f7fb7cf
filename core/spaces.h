// Observation and action spaces: the only vocabulary environments and agents share.
#ifndef QWR_CORE_SPACES_H_
#define QWR_CORE_SPACES_H_

#include <string>
#include <vector>

namespace qwr::core {

// A continuous box [low, high]^dim or a discrete set {0, ..., n-1}. A discrete action travels
// as one double holding the index.
struct ActionSpace {
  enum class Kind { kBox, kDiscrete };
  Kind kind = Kind::kBox;
  std::vector<double> low, high;  // kBox: per-dimension bounds
  int n = 0;                      // kDiscrete: number of actions

  static ActionSpace Box(std::vector<double> low, std::vector<double> high) {
    return {Kind::kBox, std::move(low), std::move(high), 0};
  }
  static ActionSpace Discrete(int n) { return {Kind::kDiscrete, {}, {}, n}; }
  bool discrete() const { return kind == Kind::kDiscrete; }
  // doubles per action: the box dimension, or 1 for a discrete index
  int size() const { return discrete() ? 1 : static_cast<int>(low.size()); }
  std::string ToString() const;  // "Box(3, [-1, 1])" or "Discrete(6)"
  bool operator==(const ActionSpace&) const = default;
};

// What an agent is built for: observation shape (e.g. {11} or {C, 10, 10}) and action space.
struct Spaces {
  std::vector<int> obs_shape;
  ActionSpace action;
  int obs_size() const {
    int n = 1;
    for (int d : obs_shape) n *= d;
    return n;
  }
};

}  // namespace qwr::core

#endif  // QWR_CORE_SPACES_H_
