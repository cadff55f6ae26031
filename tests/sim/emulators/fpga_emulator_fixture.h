#pragma once

// The fixture of the FPGA client against the emulator over loopback (fpga_emulator_test.cc,
// fpga_link_faults_test.cc): the twin behind the wire, and a frame comparison.
#include "pettwin/sim/fpga_emulator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "pettwin/common/units.h"
#include "pettwin/estimator/pose.h"
#include "pettwin/hw/fpga_udp_bus.h"
#include "pettwin/sim/twin_encoder_bus.h"
#include "test_rig.h"

namespace pettwin::sim {

// A wait for a reply the emulator's thread will send: a loaded machine may schedule that thread
// late, and the wait ends as soon as the reply is in, so it costs only when a test is failing.
inline constexpr double kThreadedReplyTimeoutS = 1.0;

// Identification reads the client makes in Open: hardware, firmware, ETH_STATUS, STATUS,
// GIT_DESC and the project's extension register.
inline constexpr int kIdentifyReads = 6;

inline bool SameFrame(const hw::EncoderFrame& a, const hw::EncoderFrame& b, std::string* why) {
  if (a.channel_count != b.channel_count) {
    *why = "channel_count";
    return false;
  }
  for (int c = 0; c < hw::kMaxEncoderChannels; ++c) {
    const auto i = static_cast<std::size_t>(c);
    if (a.counts[i] != b.counts[i] || a.index_active[i] != b.index_active[i] ||
        a.index_latched[i] != b.index_latched[i] ||
        a.index_latch_counts[i] != b.index_latch_counts[i]) {
      *why = "channel " + std::to_string(c);
      return false;
    }
  }
  return true;
}

class FpgaEmulatorTest : public ::testing::Test {
 protected:
  FpgaEmulatorTest()
      : rig_(testing::NominalRig()),
        twin_(rig_, ChannelParams{}, AsBuiltDeviations::None(6)),
        encoders_(6) {}

  // Each string's first index pulse half way along the extensions MoveTo goes through, so that
  // the motion fires and latches it; leaves the helmet at the nominal pose.
  void PlaceIndexPulsesOnTheTrajectory() {
    std::vector<double> low(6, 1.0);
    std::vector<double> high(6, 0.0);
    for (int k = 0; k <= 1000; ++k) {
      MoveTo(k);
      for (int i = 0; i < 6; ++i) {
        low[i] = std::min(low[i], twin_.Extension(i));
        high[i] = std::max(high[i], twin_.Extension(i));
      }
    }
    for (int i = 0; i < 6; ++i) encoders_[i].first_index_m = (low[i] + high[i]) / 2;
    twin_.SetPoses(Eigen::Isometry3d::Identity(), Eigen::Isometry3d::Identity());
  }

  std::unique_ptr<TwinEncoderBus> Bus(SamplingParams sampling = {}) {
    return std::make_unique<TwinEncoderBus>(twin_, rig_, encoders_, 1.5, sampling, 7);
  }

  hw::FpgaUdpOptions Client(const FpgaEmulator& emulator) {
    hw::FpgaUdpOptions options;
    options.board_ip = "127.0.0.1";
    options.port = emulator.port();
    options.identify_timeout_s = kThreadedReplyTimeoutS;  // Open is served from another thread
    return options;
  }

  // The helmet on a 2 mm, 2 deg excursion at sample k of a 1 kHz trajectory.
  void MoveTo(int k) {
    const double t = k * 1e-3;
    estimator::PoseXyzZyx pose;
    pose.p = Eigen::Vector3d(0.002 * std::sin(2 * common::kPi * t),
                             0.0015 * std::sin(3 * common::kPi * t),
                             0.002 * std::cos(2 * common::kPi * t) - 0.002);
    pose.roll = testing::Degrees(2) * std::sin(2 * common::kPi * t);
    twin_.SetPoses(Eigen::Isometry3d::Identity(), estimator::ToIsometry(pose));
  }

  // Open, with the emulator served one request at a time from a second thread until it is done.
  static hw::BusStatus OpenStepped(hw::FpgaUdpBus* client, FpgaEmulator* emulator) {
    std::atomic<bool> done = false;
    std::thread serve([emulator, &done] {
      while (!done) emulator->ServeOne(0.002);
    });
    const hw::BusStatus status = client->Open();
    done = true;
    serve.join();
    return status;
  }

  // One real-time read in lock step: request, serve, reply.
  static hw::BusStatus ReadStepped(hw::FpgaUdpBus* client, FpgaEmulator* emulator, double now_s,
                                   hw::EncoderFrame* frame) {
    const hw::BusStatus sent = client->BeginRead(now_s);
    if (sent != hw::BusStatus::kOk) return sent;
    emulator->ServeOne(1.0);
    return client->FinishRead(frame);
  }

  estimator::RigGeometry rig_;
  RigTwin twin_;
  std::vector<EncoderModelParams> encoders_;
};

}  // namespace pettwin::sim
