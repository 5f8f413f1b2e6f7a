#include "hil/controller/rbf.hpp"

#include <cmath>
#include <stdexcept>

namespace hil::controller {

GaussianRbfNetwork::GaussianRbfNetwork(int input_dim, const RbfParams& params)
    : width_(params.width) {
  if (input_dim < 1) throw std::invalid_argument("GaussianRbfNetwork: input_dim must be >= 1");
  if (params.points_per_axis < 1) {
    throw std::invalid_argument("GaussianRbfNetwork: points_per_axis must be >= 1");
  }
  if (!(params.width > 0.0) || !std::isfinite(params.width)) {
    throw std::invalid_argument("GaussianRbfNetwork: width must be finite and > 0");
  }
  if (!std::isfinite(params.centre_min) || !std::isfinite(params.centre_max) ||
      params.centre_max < params.centre_min) {
    throw std::invalid_argument("GaussianRbfNetwork: need finite centre_min <= centre_max");
  }
  const int points = params.points_per_axis;
  int nodes = 1;
  for (int d = 0; d < input_dim; ++d) nodes *= points;

  Eigen::VectorXd axis(points);
  if (points == 1) {
    axis(0) = 0.5 * (params.centre_min + params.centre_max);
  } else {
    const double spacing = (params.centre_max - params.centre_min) / (points - 1);
    for (int i = 0; i < points; ++i) axis(i) = params.centre_min + i * spacing;
  }

  // Odometer ordering: the last axis varies fastest (see the header).
  centres_.resize(input_dim, nodes);
  for (int j = 0; j < nodes; ++j) {
    int rest = j;
    for (int d = input_dim - 1; d >= 0; --d) {
      centres_(d, j) = axis(rest % points);
      rest /= points;
    }
  }
}

void GaussianRbfNetwork::evaluate(const Eigen::Ref<const Eigen::VectorXd>& x,
                                  Eigen::VectorXd& phi) const {
  if (x.size() != centres_.rows()) {
    throw std::invalid_argument("GaussianRbfNetwork::evaluate: input size mismatch");
  }
  if (phi.size() != centres_.cols()) phi.resize(centres_.cols());
  const double inv_width_sq = 1.0 / (width_ * width_);
  for (Eigen::Index j = 0; j < centres_.cols(); ++j) {
    // Explicit loop (not an Eigen reduction) so the summation order is fixed and obvious.
    double distance_sq = 0.0;
    for (Eigen::Index d = 0; d < centres_.rows(); ++d) {
      const double diff = x(d) - centres_(d, j);
      distance_sq += diff * diff;
    }
    phi(j) = std::exp(-distance_sq * inv_width_sq);  // (47)
  }
}

Eigen::VectorXd GaussianRbfNetwork::evaluate(const Eigen::Ref<const Eigen::VectorXd>& x) const {
  Eigen::VectorXd phi(centres_.cols());
  evaluate(x, phi);
  return phi;
}

}  // namespace hil::controller
