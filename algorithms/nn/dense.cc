#include "algorithms/nn/dense.h"

#include <cmath>

#include "algorithms/nn/gemm.h"

namespace qwr::nn {

template <typename T>
void FillUniform(Eigen::Ref<Mat<T>> values, double limit, core::Rng& rng) {
  for (Eigen::Index j = 0; j < values.cols(); ++j) {
    for (Eigen::Index i = 0; i < values.rows(); ++i) {
      values(i, j) = static_cast<T>(rng.Uniform(-limit, limit));
    }
  }
}

template <typename T>
Dense<T>::Dense(int in, int out)
    : w_(Mat<T>::Zero(out, in)),
      dw_(Mat<T>::Zero(out, in)),
      b_(Vec<T>::Zero(out)),
      db_(Vec<T>::Zero(out)) {}

template <typename T>
void Dense<T>::Init(InitScheme scheme, core::Rng& rng) {
  const double fan_in = in(), fan_out = out();
  const double limit = scheme == InitScheme::kGlorotUniform ? std::sqrt(6.0 / (fan_in + fan_out))
                                                            : std::sqrt(6.0 / fan_in);
  InitUniform(limit, rng);
}

template <typename T>
void Dense<T>::InitUniform(double limit, core::Rng& rng) {
  FillUniform<T>(w_, limit, rng);
  b_.setZero();
}

namespace {

// y += b per block of columns, while the block is in cache
template <typename T>
class AddBias final : public ColumnEpilogue<T> {
 public:
  AddBias(Mat<T>& y, const Vec<T>& b) : y_(y), b_(b) {}
  void operator()(Eigen::Index begin, Eigen::Index end) override {
    y_.middleCols(begin, end - begin).colwise() += b_;
  }

 private:
  Mat<T>& y_;
  const Vec<T>& b_;
};

}  // namespace

template <typename T>
const Mat<T>& Dense<T>::Forward(const ConstRef<T>& x) {
  y_.resize(w_.rows(), x.cols());
  AddBias<T> bias(y_, b_);
  MatMul<T>(w_, /*trans_a=*/false, x, /*trans_b=*/false, y_, /*accumulate=*/false, &bias);
  return y_;
}

template <typename T>
const Mat<T>& Dense<T>::Backward(const ConstRef<T>& x, const ConstRef<T>& dy, bool need_dx) {
  MatMul<T>(dy, /*trans_a=*/false, x, /*trans_b=*/true, dw_);
  db_.noalias() = dy.rowwise().sum();
  if (need_dx) {
    dx_.resize(w_.cols(), dy.cols());
    MatMul<T>(w_, /*trans_a=*/true, dy, /*trans_b=*/false, dx_);
  }
  return dx_;
}

template <typename T>
void Dense<T>::AppendParams(ParamList<T>& out, bool include_bias) {
  out.push_back(ViewOf<T>(w_, dw_));
  if (include_bias) out.push_back(ViewOf<T>(b_, db_));
}

template <typename T>
void Dense<T>::AppendParams(ConstParamList<T>& out, bool include_bias) const {
  out.push_back(ConstViewOf<T>(w_, dw_));
  if (include_bias) out.push_back(ConstViewOf<T>(b_, db_));
}

template void FillUniform<float>(Eigen::Ref<Mat<float>>, double, core::Rng&);
template void FillUniform<double>(Eigen::Ref<Mat<double>>, double, core::Rng&);
template class Dense<float>;
template class Dense<double>;

}  // namespace qwr::nn
