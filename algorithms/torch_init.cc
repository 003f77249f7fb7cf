#include "algorithms/torch_init.h"

#include <Eigen/QR>
#include <cmath>

namespace qwr::algorithms {

void TorchDefaultInit(nn::Dense<float>& layer, core::Rng& rng) {
  const double limit = 1.0 / std::sqrt(static_cast<double>(layer.in()));
  for (int i = 0; i < layer.out(); ++i) {
    for (int j = 0; j < layer.in(); ++j) layer.w()(i, j) = float(rng.Uniform(-limit, limit));
  }
  for (int i = 0; i < layer.out(); ++i) layer.b()(i) = float(rng.Uniform(-limit, limit));
}

void TorchDefaultInit(nn::Mlp<float>& mlp, core::Rng& rng) {
  for (int i = 0; i < mlp.num_layers(); ++i) TorchDefaultInit(mlp.layer(i), rng);
}

void OrthogonalInit(nn::Dense<float>& layer, double gain, double bias, core::Rng& rng) {
  // torch flattens W to (rows = out, cols = in) and transposes when rows < cols, so that the
  // decomposed matrix is tall; torch/nn/init.py orthogonal_
  const int rows = layer.out(), cols = layer.in();
  const bool transpose = rows < cols;
  const int tall = transpose ? cols : rows, wide = transpose ? rows : cols;
  Eigen::MatrixXd a(tall, wide);
  for (int i = 0; i < tall; ++i) {
    for (int j = 0; j < wide; ++j) a(i, j) = rng.Normal();
  }
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(a);
  Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(tall, wide);
  const Eigen::MatrixXd r = qr.matrixQR().topRows(wide).triangularView<Eigen::Upper>();
  // make the decomposition unique: columns of Q times sign(diag(R))
  for (int j = 0; j < wide; ++j) {
    if (r(j, j) < 0) q.col(j) = -q.col(j);
  }
  const Eigen::MatrixXd w = transpose ? Eigen::MatrixXd(q.transpose()) : q;
  layer.w() = (gain * w).cast<float>();
  layer.b().setConstant(static_cast<float>(bias));
}

}  // namespace qwr::algorithms
