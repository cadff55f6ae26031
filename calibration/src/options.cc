#include "pettwin/calibration/options.h"

namespace pettwin::calibration {

std::string_view ToString(ExitPointModel model) {
  return model == ExitPointModel::kFixed ? "fixed" : "contact";
}

std::string_view ToString(RobustLoss loss) {
  switch (loss) {
    case RobustLoss::kNone:
      return "none";
    case RobustLoss::kHuber:
      return "huber";
    case RobustLoss::kCauchy:
      return "cauchy";
  }
  return "?";
}

}  // namespace pettwin::calibration
