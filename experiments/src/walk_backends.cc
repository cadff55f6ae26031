#include "pettwin/experiments/walk_backends.h"

#include <stdexcept>

#include "pettwin/experiments/seeds.h"

namespace pettwin::experiments {
namespace {

// How long the lockstep board waits for a request the client has already sent.
constexpr double kLockstepServeS = 0.1;
// How long the lockstep tracker client waits for its reply: a timeout would leave the emulator
// reading the twin while the loop moves it, so far beyond any load.
constexpr double kLockstepReplyS = 5.0;

hw::NdiTrackerOptions LockstepNdiClient(std::uint16_t port, double latency_s) {
  hw::NdiTrackerOptions options;
  options.host = "127.0.0.1";
  options.port = port;
  options.latency_s = latency_s;
  options.reply_timeout_s = kLockstepReplyS;
  return options;
}

sim::NdiEmulatorOptions LockstepNdiEmulator(const std::vector<int>& handles) {
  sim::NdiEmulatorOptions options;
  options.handles = handles;
  return options;
}

}  // namespace

Eigen::Isometry3d Ur5BaseInWalkWorld() {
  return hw::UrForward(hw::Ur(hw::UrModel::kUr5), sim::UrEmulatorOptions{}.q_seed).inverse();
}

LockstepFpgaBus::LockstepFpgaBus(hw::EncoderBus* board_bus, const sim::FpgaFaults& faults)
    : faults_(faults), board_(board_bus, sim::FpgaEmulatorOptions{}, [this] { return clock_s_; }) {
  std::string why;
  if (!faults_.Valid(&why)) throw std::invalid_argument("FPGA faults: " + why);
  hw::FpgaUdpOptions options;
  options.board_ip = "127.0.0.1";
  options.port = board_.port();
  client_ = std::make_unique<hw::FpgaUdpBus>(options);
}

hw::BusStatus LockstepFpgaBus::Open() {
  board_.Start();
  const hw::BusStatus status = client_->Open();
  board_.Stop();
  board_.SetFaults(faults_);
  return status;
}

hw::BusStatus LockstepFpgaBus::Read(double now_s, hw::EncoderFrame* frame) {
  clock_s_ = now_s;
  const hw::BusStatus sent = client_->BeginRead(now_s);
  if (sent != hw::BusStatus::kOk) return sent;
  board_.ServeOne(kLockstepServeS);
  return client_->FinishRead(frame);
}

hw::BusStatus LockstepFpgaBus::Preload(int channel, std::int32_t counts) {
  const hw::BusStatus status = client_->Preload(channel, counts);
  if (status == hw::BusStatus::kOk) board_.ServeOne(kLockstepServeS);
  return status;
}

LockstepNdiTracker::LockstepNdiTracker(hw::OpticalTracker* twin_tracker,
                                       const std::vector<int>& handles, double latency_s)
    : emulator_(twin_tracker, LockstepNdiEmulator(handles),
                [this] { return clock_s_.load(); }),
      client_(std::make_unique<hw::NdiTcpTracker>(LockstepNdiClient(emulator_.port(), latency_s))) {
}

hw::TrackerStatus LockstepNdiTracker::Open() {
  emulator_.Start();
  return client_->Open();
}

hw::TrackerStatus LockstepNdiTracker::Read(double now_s, hw::OpticalFrame* frame) {
  clock_s_ = now_s;
  return client_->Read(now_s, frame);
}

void LockstepNdiTracker::Close() {
  client_->Close();
  emulator_.Stop();
}

std::string HardwareSpec::backend_text() const {
  switch (bus) {
    case Bus::kSim:
      return "sim";
    case Bus::kFpga:
      return "fpga:" + fpga_ip + ":" + std::to_string(fpga_port);
    case Bus::kReplay:
      return "replay:" + log.string();
    case Bus::kLoopback:
      return "loopback";
  }
  return "?";
}

std::string HardwareSpec::robot_text() const {
  if (bus == Bus::kReplay) return "replay";
  if (bus == Bus::kLoopback) return "loopback";
  if (robot == Robot::kInProcessUr5) return "ur5-in-process";
  return robot == Robot::kSim ? "sim" : "ur:" + ur_ip + ":" + std::to_string(ur_port);
}

namespace {

sim::UrEmulatorOptions LockstepArm() {
  sim::UrEmulatorOptions options;
  options.model = hw::UrModel::kUr5;
  options.X_world_base = Ur5BaseInWalkWorld();
  return options;
}

hw::UrRingRobotOptions Ur5Client(const std::string& ip, std::uint16_t port) {
  hw::UrRingRobotOptions options;
  options.client.robot_ip = ip;
  options.client.port = port;
  options.client.model = hw::UrModel::kUr5;
  options.X_world_base = Ur5BaseInWalkWorld();
  return options;
}

}  // namespace

LockstepUrRobot::LockstepUrRobot(sim::SimRingRobot* servo) : arm_(servo, LockstepArm()) {
  hw::UrRingRobotOptions options = Ur5Client("127.0.0.1", arm_.port());
  options.client.wait_for_first_state = false;  // this thread serves the emulator
  client_ = std::make_unique<hw::UrRingRobot>(options);
}

hw::RobotStatus LockstepUrRobot::Open() {
  const hw::RobotStatus status = client_->Open();
  if (status != hw::RobotStatus::kOk) return status;
  return arm_.Accept(kLockstepServeS) ? status : hw::RobotStatus::kLinkError;
}

hw::RobotStatus LockstepUrRobot::Read(double now_s, Eigen::Isometry3d* X_world_ring) {
  if (arm_.Publish(now_s)) client_->client().WaitForState(kLockstepServeS);
  return client_->Read(now_s, X_world_ring);
}

void LockstepUrRobot::Deliver() {
  arm_.ServeCommands(kLockstepServeS, client_->client().health().scripts_sent);
}

hw::RobotStatus LockstepUrRobot::Command(double now_s, const Eigen::Isometry3d& X_world_ring) {
  const hw::RobotStatus status = client_->Command(now_s, X_world_ring);
  Deliver();
  return status;
}

void LockstepUrRobot::Stop(double now_s) {
  client_->Stop(now_s);
  Deliver();
}

WalkBackends::WalkBackends(const HardwareSpec& spec, const WalkConfig& config,
                           const estimator::RigGeometry& drawing, const estimator::RigGeometry& rig,
                           std::vector<hw::RawRecord> replay_log) {
  std::string why;
  if (!config.Valid(&why)) throw std::invalid_argument("walk: " + why);
  if (config.fusion.enabled && spec.bus != HardwareSpec::Bus::kSim &&
      spec.bus != HardwareSpec::Bus::kLoopback) {
    throw std::invalid_argument(
        "fusion: runs on the twin only so far (--backend sim, or kind hil_loopback)");
  }
  hardware_.bus = BuildBus(spec, config, drawing, rig, std::move(replay_log));
  hardware_.robot = BuildRobot(spec, config.servo);
}

hw::EncoderBus* WalkBackends::BuildBus(const HardwareSpec& spec, const WalkConfig& config,
                                       const estimator::RigGeometry& drawing,
                                       const estimator::RigGeometry& rig,
                                       std::vector<hw::RawRecord> replay_log) {
  switch (spec.bus) {
    case HardwareSpec::Bus::kSim:
    case HardwareSpec::Bus::kLoopback:
      twin_.emplace(config.setup.twin, drawing, rig, TwinSeedsFor(config.setup.seed));
      truth_.emplace(twin_->twin);
      hardware_.twin = &*twin_;
      hardware_.truth = &*truth_;
      if (config.fusion.enabled) {
        twin_sensors_.emplace(twin_->twin, config.fusion, config.setup.seed);
        hardware_.twin_sensors = &*twin_sensors_;
        hardware_.tracker = &twin_sensors_->tracker;
        hardware_.imu = &twin_sensors_->imu;  // no wire protocol: the twin's IMU in-process
      }
      if (spec.bus == HardwareSpec::Bus::kSim) return &twin_->bus;
      if (config.fusion.enabled) {
        const sim::OpticalTrackerParams& tracker = config.fusion.tracker;
        loopback_tracker_ = std::make_unique<LockstepNdiTracker>(
            &twin_sensors_->tracker,
            std::vector<int>{tracker.helmet_tool.handle, tracker.head_tool.handle},
            tracker.latency_s);
        hardware_.tracker = loopback_tracker_.get();
      }
      loopback_ = std::make_unique<LockstepFpgaBus>(&twin_->bus, spec.loopback_faults);
      return loopback_.get();
    case HardwareSpec::Bus::kFpga: {
      hw::FpgaUdpOptions options;
      options.board_ip = spec.fpga_ip;
      options.port = spec.fpga_port;
      fpga_ = std::make_unique<hw::FpgaUdpBus>(options);
      hardware_.paced = true;
      return fpga_.get();
    }
    case HardwareSpec::Bus::kReplay:
      replay_ = std::make_unique<hw::RawLogReplay>(std::move(replay_log));
      hardware_.logged_clock = [this] { return replay_->NextReadTime(); };
      return &replay_->bus();
  }
  throw std::invalid_argument("hardware spec: unknown bus");
}

hw::RingRobot* WalkBackends::BuildRobot(const HardwareSpec& spec,
                                        const sim::RingServoParams& servo) {
  if (replay_) return &replay_->robot();
  if (spec.robot == HardwareSpec::Robot::kUr) {
    ur_ = std::make_unique<hw::UrRingRobot>(Ur5Client(spec.ur_ip, spec.ur_port));
    return ur_.get();
  }
  servo_.emplace(servo, Eigen::Isometry3d::Identity());
  if (twin_) hardware_.ring = &*servo_;
  if (spec.bus == HardwareSpec::Bus::kLoopback) {
    loopback_robot_ = std::make_unique<LockstepUrRobot>(&*servo_);
    return loopback_robot_.get();
  }
  if (spec.robot == HardwareSpec::Robot::kInProcessUr5) {
    in_process_ur5_ =
        std::make_unique<sim::InProcessUr5>(&*servo_, LockstepArm(), Ur5Client("", 0));
    return in_process_ur5_.get();
  }
  return &*servo_;
}

void WalkBackends::Record(hw::RawLogWriter* recorder) {
  recorder_ = recorder;
  recording_bus_ = std::make_unique<hw::RecordingBus>(hardware_.bus, recorder);
  recording_robot_ = std::make_unique<hw::RecordingRobot>(hardware_.robot, recorder);
  hardware_.bus = recording_bus_.get();
  hardware_.robot = recording_robot_.get();
  if (hardware_.tracker != nullptr) {
    recording_tracker_ = std::make_unique<hw::RecordingTracker>(hardware_.tracker, recorder);
    hardware_.tracker = recording_tracker_.get();
  }
}

}  // namespace pettwin::experiments
