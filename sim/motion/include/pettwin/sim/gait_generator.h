#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "pettwin/sim/head_motion.h"

#include "pettwin/common/stop.h"
#include "pettwin/common/units.h"

// Synthetic head motion of treadmill (or overground) walking: cyclic motion at the step and
// stride frequencies with harmonics, slow treadmill wander and seeded stride-to-stride
// variability. Defaults: the 15 s OpenSim treadmill walk of ../shared/reference/head-motion.md,
// section 4 (docs/head-motion.md lists them).
namespace pettwin::sim {

enum class GaitFrequency {
  kStep,    // twice per stride: vertical, fore-aft, pitch
  kStride,  // once per stride: sideways, roll and yaw
};

// Harmonic `multiple` of an axis's fundamental: relative_amplitude * sin(multiple * phase +
// phase_rad), the phase running 2 pi per cycle of the axis's frequency.
struct GaitHarmonic {
  int multiple = 1;
  double relative_amplitude = 1;
  double phase_rad = 0;
};

// One axis of the cyclic motion. The harmonics' sum is scaled so that one clean cycle spans
// `pp` peak to peak (mm or deg as the field of GaitParams says).
struct GaitAxis {
  double pp = 0;
  GaitFrequency frequency = GaitFrequency::kStep;
  std::vector<GaitHarmonic> harmonics;
};

struct GaitParams {
  // Walking speed: with treadmill = false the head progresses along +x at this speed; on a
  // treadmill the belt carries it away and the head stays.
  double speed_m_s = 1.13;
  bool treadmill = true;
  double cadence_steps_per_min = 98.4;  // step frequency 1.64 Hz, stride 0.82 Hz

  // Per-stride peak-to-peak of the cyclic motion in the walking frame (x forward, y left, z up).
  // The harmonic phases are illustrative (vertical and pitch peak at mid-stance, sideways sway
  // toward the stance foot), not fitted to the recording.
  GaitAxis ap_mm{15, GaitFrequency::kStep, {{1, 1, 0}, {2, 0.25, 0.5}}};
  GaitAxis ml_mm{89, GaitFrequency::kStride, {{1, 1, 0}, {3, 0.1, 0}}};
  GaitAxis v_mm{43, GaitFrequency::kStep, {{1, 1, -common::kPi / 2}, {2, 0.15, 0}}};
  // Angles by the published names (intrinsic ZYX, rotation about z = roll). The reference's
  // anatomical names differ: its yaw (about up, 5.1 deg) is roll here, its roll (about forward,
  // 3.4 deg) is yaw here; pitch (about left, nose down positive) is the same.
  GaitAxis roll_deg{5.1, GaitFrequency::kStride, {{1, 1, common::kPi / 2}, {3, 0.1, 0}}};
  GaitAxis pitch_deg{3.5, GaitFrequency::kStep, {{1, 1, -common::kPi / 2}, {2, 0.2, 0}}};
  GaitAxis yaw_deg{3.4, GaitFrequency::kStride, {{1, 1, 0}, {3, 0.15, 0}}};

  // Slow treadmill wander of the mean position: per axis a sum of `wander_components` sinusoids
  // of random frequency in [wander_min_hz, wander_max_hz] and random phase, scaled so that its
  // peak-to-peak over the whole record is wander_pp_mm (the recording's < 0.4 Hz component:
  // 82 / 101 / 55 mm). Zero turns it off.
  Eigen::Vector3d wander_pp_mm{82, 101, 55};
  double wander_min_hz = 0.1;
  double wander_max_hz = 0.4;
  int wander_components = 8;

  // Stride-to-stride variability: each stride's duration and each axis's amplitude are scaled by
  // 1 + jitter * N(0, 1); amplitudes blend smoothly from one stride's centre to the next.
  double cadence_jitter = 0.02;
  double amplitude_jitter = 0.10;

  std::uint64_t seed = 1;  // std::mt19937_64; the same seed gives the same trajectory
  double duration_s = 60;
  double rate_hz = 1000;

  // False, with "field: what" in *why, for parameters the generator cannot use.
  bool Valid(std::string* why) const;
};

// The helmet trajectory from t = 0 to duration_s at rate_hz. Throws std::invalid_argument on
// parameters it cannot use (Valid()), naming the field, and common::Stopped when `stop` asks
// (polled every common::kStopPollEvery samples).
HeadTrajectory GenerateGait(const GaitParams& params, const common::StopRequest& stop = {});

}  // namespace pettwin::sim
