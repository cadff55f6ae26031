#include "pettwin/experiments/calibration_recording.h"

#include <cstdint>

#include "pettwin/estimator/forward_kinematics.h"

namespace pettwin::experiments {
namespace {

calibration::CalibrationData EmptyData(const estimator::RigGeometry& rig,
                                       const estimator::ChannelConversions& conversions) {
  calibration::CalibrationData data;
  for (const auto& s : rig.strings) {
    data.string_ids.push_back(s.id);
    data.counts_per_m.push_back(conversions[s.channel].counts_per_m);
    data.homing_offset_m.push_back(conversions[s.channel].homing_offset_m);
  }
  return data;
}

}  // namespace

RecordedSet Record(Bench* bench, const estimator::RigGeometry& rig,
                   const std::vector<Eigen::Isometry3d>& X_ring_helmet, bool home_first,
                   const RunControl& control, int* done, int total) {
  RecordedSet r;
  r.data = EmptyData(rig, bench->conversions());
  r.commanded = static_cast<int>(X_ring_helmet.size());
  std::vector<Eigen::Isometry3d> targets;
  if (home_first) targets.push_back(estimator::ForwardKinematics::NominalPose());
  targets.insert(targets.end(), X_ring_helmet.begin(), X_ring_helmet.end());
  for (const auto& X : targets) {
    // One move reads a hold's samples (a fraction of a second of wall time): poll per move.
    if (control.StopRequested()) break;
    const Bench::Reading reading = bench->MoveTo(bench->CommandFor(X));
    control.Progress(++*done, total);
    if (!reading.delivered) {
      ++r.undelivered;
      continue;
    }
    r.data.X_base_tcp.push_back(reading.X_base_tcp_reported);
    std::vector<std::int32_t> counts;
    for (const auto& s : rig.strings) counts.push_back(reading.frame.counts[s.channel]);
    r.data.counts.push_back(counts);
    r.X_ring_helmet_true.push_back(reading.X_ring_helmet_true);
    r.frames.push_back(reading.frame);
  }
  return r;
}

}  // namespace pettwin::experiments
