#pragma once

namespace pettwin::estimator {

// The chi-square quantile: the x with P(X > x) = upper_tail for X ~ chi^2(dof). dof >= 1,
// 0 < upper_tail < 1.
double ChiSquareUpperQuantile(int dof, double upper_tail);

// The residual test on a least-squares fit of more strings than the pose has freedoms
// (docs/trust.md): with every reading's error independent with SD `reading_sd_m`,
// |r|^2 / sd^2 of the fit's residual r is chi-square with (strings - 6) degrees of freedom. A
// fault that the pose cannot absorb raises it. The threshold is the quantile of
// `false_alarm_probability` per sample.
class ResidualTest {
 public:
  ResidualTest() = default;
  // `dof` >= 1.
  ResidualTest(int dof, double reading_sd_m, double false_alarm_probability);

  double Statistic(double residual_m) const { return residual_m * residual_m * inverse_variance_; }
  bool Passes(double residual_m) const { return Statistic(residual_m) <= threshold_; }
  double threshold() const { return threshold_; }
  double threshold_residual_m() const { return threshold_residual_m_; }  // |r| at the threshold

 private:
  double inverse_variance_ = 0;
  double threshold_ = 0;
  double threshold_residual_m_ = 0;
};

}  // namespace pettwin::estimator
