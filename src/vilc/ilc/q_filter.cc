#include "vilc/ilc/q_filter.h"

#include <algorithm>
#include <cmath>

namespace vilc {

Status QFilterOptions::Validate() const {
  if (!kQFilterSigmaRange.Contains(sigma)) {
    return InvalidArgument("Q-filter needs sigma in {}, got {}", kQFilterSigmaRange.ToString(),
                           sigma);
  }
  if (!kQFilterRadiusRange.Contains(radius)) {
    return InvalidArgument("Q-filter needs radius in {}, got {}", kQFilterRadiusRange.ToString(),
                           radius);
  }
  return Status::Ok();
}

Eigen::MatrixXd ApplyQFilter(const QFilterOptions& options, const Eigen::MatrixXd& signal) {
  if (!options.enabled) {
    return signal;
  }
  const Status valid = options.Validate();
  VILC_CHECK(valid.ok(), "invalid Q-filter options: {}", valid.message());
  const int radius =
      options.radius > 0 ? options.radius : static_cast<int>(std::ceil(3.0 * options.sigma));
  Eigen::VectorXd kernel(2 * radius + 1);
  for (int k = -radius; k <= radius; ++k) {
    kernel[k + radius] = std::exp(-0.5 * k * k / (options.sigma * options.sigma));
  }
  const Eigen::Index count = signal.rows();
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(count, signal.cols());
  for (Eigen::Index i = 0; i < count; ++i) {
    double weight = 0.0;
    for (int k = -radius; k <= radius; ++k) {
      const Eigen::Index m = i + k;
      if (m >= 0 && m < count) {
        out.row(i) += kernel[k + radius] * signal.row(m);
        weight += kernel[k + radius];
      }
    }
    out.row(i) /= weight;
  }
  return out;
}

}  // namespace vilc
