#include "pettwin/experiments/twin_setup.h"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

#include "pettwin/common/units.h"
#include "pettwin/common/valid.h"

namespace pettwin::experiments {
namespace {

// Homing by hand: each measuring end is drawn to 1 mm from its encoder body, below every first
// index, and back, over this long.
constexpr double kHomingDurationS = 1.0;
constexpr double kHomingRetractM = 1e-3;

// What common::Stopped says.
constexpr const char* kHomingStep = "homing the strings";

// The next delivered frame, within a second of reads; a bus that delivers none is broken.
void ReadDelivered(hw::EncoderBus* bus, double dt, const common::StopRequest& stop, double* time_s,
                   hw::EncoderFrame* frame) {
  for (double waited_s = 0; waited_s < 1.0; waited_s += dt) {
    common::ThrowIfStopped(stop, kHomingStep);
    const hw::BusStatus status = bus->Read(*time_s, frame);
    *time_s += dt;
    if (status == hw::BusStatus::kOk) return;
  }
  throw std::runtime_error("homing: the encoder bus delivered no frame in 1 s of reads");
}

}  // namespace

bool TwinSetup::Valid(std::string* why) const {
  if (!common::PartValid("twin", twin, why)) return false;
  if (!common::PartValid("homing", homing, why)) return false;
  if (!common::PartValid("estimator", estimator, why)) return false;
  // Below 100 Hz a 1 s homing sees too few frames and the loop's servo steps grow coarse.
  if (!(std::isfinite(sample_rate_hz) && sample_rate_hz >= 100 &&
        sample_rate_hz <= kMaxSampleRateHz)) {
    return common::Invalid(
        why, fmt::format("sample_rate_hz: must lie in [100, {:g}] Hz", kMaxSampleRateHz));
  }
  return true;
}

std::vector<estimator::EncoderIndexRecord> IndexRecords(
    const std::vector<sim::EncoderModelParams>& encoders) {
  std::vector<estimator::EncoderIndexRecord> records;
  for (const auto& e : encoders) {
    records.push_back({.first_index_reading_m = e.first_index_m,
                       .range_m = e.range_m,
                       .index_spacing_m = e.index_spacing_counts / e.counts_per_m});
  }
  return records;
}

estimator::ChannelConversions Home(const control::HomingConfig& config,
                                   const estimator::RigGeometry& rig,
                                   const std::vector<estimator::EncoderIndexRecord>& records,
                                   double sample_rate_hz, hw::EncoderBus* bus, sim::TwinRig* twin,
                                   const common::StopRequest& stop, double* time_s,
                                   std::string* report) {
  const double dt = 1.0 / sample_rate_hz;
  hw::EncoderFrame frame;
  estimator::ChannelConversions conversions;

  if (config.method == control::HomingMethod::kFixture) {
    // The helmet is held at the nominal pose (where the twin starts).
    ReadDelivered(bus, dt, stop, time_s, &frame);
    const std::string error = control::HomeAtFixture(rig, frame, records, config.counts_per_m,
                                                     config.string_offset_m, &conversions);
    if (!error.empty()) throw std::runtime_error("fixture homing failed: " + error);
    *report = "fixture at the nominal pose";
    return conversions;
  }

  control::IndexHoming homing(rig, records, config.counts_per_m);
  const int samples = static_cast<int>(std::lround(kHomingDurationS * sample_rate_hz));
  for (int k = 0; k <= samples; ++k) {
    common::ThrowIfStopped(stop, kHomingStep);
    if (twin != nullptr) {
      // In and back out again: a triangle from the attached extension to the retract point.
      const double t = 1.0 - std::abs(2.0 * k / samples - 1.0);
      for (int i = 0; i < rig.string_count(); ++i) {
        twin->bus.Unhook(i, (1 - t) * twin->twin.Extension(i) + t * kHomingRetractM);
      }
    }
    if (bus->Read(*time_s, &frame) == hw::BusStatus::kOk) homing.Feed(frame);
    *time_s += dt;
  }
  if (twin != nullptr) {
    for (int i = 0; i < rig.string_count(); ++i) twin->bus.Reattach(i);
  }
  if (!homing.done()) {
    std::string ids;
    for (int id : homing.missing()) ids += (ids.empty() ? "" : ", ") + std::to_string(id);
    throw std::runtime_error("index homing failed: the first index pulse of string(s) " + ids +
                             " never fired while the measuring end was retracted" +
                             (twin == nullptr ? " (on hardware, home with homing: fixture)" : ""));
  }
  ReadDelivered(bus, dt, stop, time_s, &frame);
  const std::string implausible = homing.CheckPlausible(frame);
  if (!implausible.empty()) throw std::runtime_error("index homing failed: " + implausible);
  *report = fmt::format("index: every string retracted to {:.0f} mm and back",
                        common::MToMm(kHomingRetractM));
  return homing.conversions();
}

}  // namespace pettwin::experiments
