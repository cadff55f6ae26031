#include "pettwin/estimator/fault_detection.h"

#include <cassert>
#include <cmath>

namespace pettwin::estimator {
namespace {

// P(X > x) for X ~ chi^2(dof), by the closed forms for 1 and 2 degrees of freedom and the
// recurrence Q(k + 2, x) = Q(k, x) + (x/2)^(k/2) e^(-x/2) / Gamma(k/2 + 1).
double ChiSquareUpperTail(int dof, double x) {
  const double half = 0.5 * x;
  double q = dof % 2 == 1 ? std::erfc(std::sqrt(half)) : std::exp(-half);
  for (int k = dof % 2 == 1 ? 1 : 2; k < dof; k += 2) {
    q += std::exp(0.5 * k * std::log(half) - half - std::lgamma(0.5 * k + 1));
  }
  return q;
}

}  // namespace

double ChiSquareUpperQuantile(int dof, double upper_tail) {
  assert(dof >= 1 && upper_tail > 0 && upper_tail < 1);
  double low = 0;
  double high = 1;
  while (ChiSquareUpperTail(dof, high) > upper_tail) high *= 2;
  for (int i = 0; i < 200 && high - low > 1e-12 * high; ++i) {
    const double mid = 0.5 * (low + high);
    (ChiSquareUpperTail(dof, mid) > upper_tail ? low : high) = mid;
  }
  return high;
}

ResidualTest::ResidualTest(int dof, double reading_sd_m, double false_alarm_probability)
    : inverse_variance_(1 / (reading_sd_m * reading_sd_m)),
      threshold_(ChiSquareUpperQuantile(dof, false_alarm_probability)),
      threshold_residual_m_(std::sqrt(threshold_ / inverse_variance_)) {}

}  // namespace pettwin::estimator
