// Truncated TD(λ) targets over a slice of consecutive steps (appendix A.4 of the QWR paper, in
// the normalized recursive form that trax computes).
//
// For a slice of L steps with rewards r_0..r_{L-1} and next-state values v_0..v_{L-1}
// (v_k = V(s_{k+1})), backwards from td_L = v_{L-1}:
//   td_k = r_k + (1 - terminated_k) · γ · ((1 - λ) · v_k + λ · td_{k+1})
// A terminated step bootstraps with 0. A time-limit truncation is not a terminal: its value
// v_k = V(s_last) of the final observation is used like any other next-state value. (trax
// masked every episode end alike, as we read its `dones`; we bootstrap truncations.)
// With L = T and no episode end this weights the t-step returns by (1-λ)λ^(t-1) for t < T and
// λ^(T-1) for t = T, which sum to 1.
#ifndef QWR_ALGORITHMS_REPLAY_TD_LAMBDA_H_
#define QWR_ALGORITHMS_REPLAY_TD_LAMBDA_H_

namespace qwr::algorithms::replay {

template <typename T>
T TdLambdaTarget(int length, const T* rewards, const bool* terminated, const T* next_values,
                 T gamma, T lambda) {
  T td = next_values[length - 1];
  for (int k = length - 1; k >= 0; --k) {
    const T bootstrap = (T(1) - lambda) * next_values[k] + lambda * td;
    td = rewards[k] + (terminated[k] ? T(0) : gamma * bootstrap);
  }
  return td;
}

}  // namespace qwr::algorithms::replay

#endif  // QWR_ALGORITHMS_REPLAY_TD_LAMBDA_H_
