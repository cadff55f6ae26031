#pragma once

#include <optional>
#include <random>
#include <vector>

#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/hw/encoder_bus.h"
#include "pettwin/hw/ground_truth.h"
#include "pettwin/sim/encoder_model.h"
#include "pettwin/sim/rig_twin.h"
#include "pettwin/sim/string_fault.h"

namespace pettwin::sim {

struct SamplingParams {
  double timestamp_jitter_s = 0;  // standard deviation of the board timestamp's jitter
  double drop_probability = 0;    // chance that a sample is not delivered
};

// The twin behind the hardware seam: each string of the RigTwin drives its own simulated
// encoder, read on the channel the rig's channel map names. Only what the FPGA gives crosses:
// counts, index state and latch, timestamp, sequence number, link health.
class TwinEncoderBus final : public hw::EncoderBus {
 public:
  // `encoders[i]`: the encoder on string i (rig order). `tension_n`: the spool spring's pull.
  TwinEncoderBus(const RigTwin& twin, const estimator::RigGeometry& rig,
                 std::vector<EncoderModelParams> encoders, double tension_n,
                 SamplingParams sampling, std::uint64_t seed);

  hw::BusStatus Open() override;
  hw::BusStatus Read(double now_s, hw::EncoderFrame* frame) override;
  hw::BusStatus Preload(int channel, std::int32_t counts) override;
  void Close() override;
  hw::LinkHealth health() const override { return health_; }

  // Homing by hand: the string is unhooked from the helmet and its measuring end held at
  // `extension_m` from fully retracted, until Reattach.
  void Unhook(int string, double extension_m);
  void Reattach(int string);

  // How many samples found a string outside its encoder's range (retracted or at its end stop).
  std::uint64_t out_of_range_samples() const { return out_of_range_; }

  // Faults of the strings and their encoders (string_fault.h), applied to every Read from now
  // on, their start times counted from `origin_s` on the bus's clock; replaces any given before.
  // Throws std::invalid_argument for an invalid fault or a string the rig does not have.
  void InjectFaults(std::vector<StringFault> faults, double origin_s);
  // The injected faults that have begun, in the order they began.
  const std::vector<StringFault>& begun_faults() const { return begun_; }

 private:
  struct FaultState {
    StringFault fault;
    int string = 0;  // its index in the rig
    bool begun = false;
    double held_m = 0;       // the extension when it began (broken, snag)
    double last_m = 0;       // the extension at the sample before (lost counts)
    double lost_counts = 0;  // missed counts not yet a whole count (lost counts)
  };

  double ExtensionOf(int string) const;
  // The extension string `string`'s encoder sees at `t_s` from the fault origin under `state`'s
  // fault, given the one it would see without; a jump of its counter adds to *jump_counts.
  double Faulted(FaultState& state, int string, double t_s, double extension_m,
                 std::int64_t* jump_counts);

  const RigTwin& twin_;
  std::vector<int> channel_of_string_;
  std::vector<int> id_of_string_;
  std::vector<EncoderModelParams> params_;
  double tension_n_;
  SamplingParams sampling_;
  std::mt19937_64 rng_;
  std::vector<EncoderModel> encoders_;
  std::vector<std::optional<double>> unhooked_m_;
  std::vector<FaultState> faults_;
  double fault_origin_s_ = 0;
  std::vector<StringFault> begun_;
  bool open_ = false;
  std::uint64_t sequence_ = 0;
  std::uint64_t out_of_range_ = 0;
  hw::LinkHealth health_;
};

// The twin's true helmet pose in the ring frame, on its own channel for scoring.
class TwinGroundTruth final : public hw::GroundTruth {
 public:
  explicit TwinGroundTruth(const RigTwin& twin) : twin_(twin) {}
  bool HelmetPose(double, Eigen::Isometry3d* X_ring_helmet) override {
    *X_ring_helmet = twin_.X_ring_helmet();
    return true;
  }

 private:
  const RigTwin& twin_;
};

}  // namespace pettwin::sim
