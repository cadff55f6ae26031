#include "src/hardware_backends.h"

#include <charconv>
#include <stdexcept>

namespace pettwin::app {
namespace {

// "IP[:PORT]" after the prefix of `option`.
void ParseAddress(const std::string& option, const std::string& text, std::string* ip,
                  std::uint16_t* port) {
  const std::size_t colon = text.rfind(':');
  *ip = text.substr(0, colon);
  if (ip->empty()) throw std::runtime_error(option + ": give the device's IPv4 address");
  if (colon == std::string::npos) return;
  const std::string digits = text.substr(colon + 1);
  unsigned value = 0;
  const auto result = std::from_chars(digits.data(), digits.data() + digits.size(), value);
  if (result.ec != std::errc() || result.ptr != digits.data() + digits.size() || value == 0 ||
      value > 65535) {
    throw std::runtime_error(option + ": port must be 1..65535, got '" + digits + "'");
  }
  *port = static_cast<std::uint16_t>(value);
}

bool StartsWith(const std::string& text, const std::string& prefix) {
  return text.compare(0, prefix.size(), prefix) == 0;
}

// How long the lockstep board waits for a request the client has already sent.
constexpr double kLockstepServeS = 0.1;

}  // namespace

Eigen::Isometry3d Ur5BaseInWalkWorld() {
  return hw::UrForward(hw::Ur(hw::UrModel::kUr5), sim::UrEmulatorOptions{}.q_seed).inverse();
}

sim::FpgaFaults FpgaFaultsFor(const Scenario& scenario) {
  sim::FpgaFaults faults;
  faults.drop = scenario.fpga_drop;
  faults.truncate = scenario.fpga_truncate;
  faults.corrupt = scenario.fpga_corrupt;
  faults.delay = scenario.fpga_delay;
  faults.delay_ms = scenario.fpga_delay_ms;
  faults.reorder = scenario.fpga_reorder;
  faults.stop_after = scenario.fpga_stop_after;
  faults.seed = experiments::SeedFor(scenario.seed, experiments::Stream::kFaults);
  return faults;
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

HardwareSpec ParseHardware(const std::string& backend, const std::string& robot) {
  HardwareSpec spec;
  if (backend.empty() || backend == "sim") {
    spec.bus = HardwareSpec::Bus::kSim;
  } else if (StartsWith(backend, "fpga:")) {
    spec.bus = HardwareSpec::Bus::kFpga;
    ParseAddress("--backend fpga", backend.substr(5), &spec.fpga_ip, &spec.fpga_port);
  } else if (StartsWith(backend, "replay:") && backend.size() > 7) {
    spec.bus = HardwareSpec::Bus::kReplay;
    spec.log = backend.substr(7);
  } else {
    throw std::runtime_error("--backend: expected sim, fpga:IP[:PORT] or replay:LOG, got '" +
                             backend + "'");
  }
  if (robot.empty() || robot == "sim") {
    spec.robot = HardwareSpec::Robot::kSim;
  } else if (StartsWith(robot, "ur:")) {
    spec.robot = HardwareSpec::Robot::kUr;
    ParseAddress("--robot ur", robot.substr(3), &spec.ur_ip, &spec.ur_port);
  } else {
    throw std::runtime_error("--robot: expected sim or ur:IP[:PORT], got '" + robot + "'");
  }
  if (spec.bus == HardwareSpec::Bus::kReplay && !robot.empty()) {
    throw std::runtime_error("--robot: a replay takes the robot's states from the log");
  }
  if (spec.bus == HardwareSpec::Bus::kSim && spec.robot != HardwareSpec::Robot::kSim) {
    throw std::runtime_error(
        "--robot ur needs --backend fpga: the twin cannot see where a real robot holds the ring");
  }
  return spec;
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

WalkBackends::WalkBackends(const HardwareSpec& spec, const Scenario& scenario,
                           const estimator::RigGeometry& rig) {
  hw::EncoderBus* bus = nullptr;
  hw::RingRobot* robot = nullptr;
  switch (spec.bus) {
    case HardwareSpec::Bus::kSim:
      twin_.emplace(scenario, rig);
      bus = &twin_->bus;
      hardware_.twin = &*twin_;
      break;
    case HardwareSpec::Bus::kFpga: {
      hw::FpgaUdpOptions options;
      options.board_ip = spec.fpga_ip;
      options.port = spec.fpga_port;
      fpga_ = std::make_unique<hw::FpgaUdpBus>(options);
      bus = fpga_.get();
      hardware_.paced = true;
      break;
    }
    case HardwareSpec::Bus::kReplay:
      replay_ = std::make_unique<hw::RawLogReplay>(hw::ReadRawLog(spec.log));
      bus = &replay_->bus();
      robot = &replay_->robot();
      break;
    case HardwareSpec::Bus::kLoopback:
      twin_.emplace(scenario, rig);
      hardware_.twin = &*twin_;
      loopback_ = std::make_unique<LockstepFpgaBus>(&twin_->bus, FpgaFaultsFor(scenario));
      bus = loopback_.get();
      break;
  }
  if (robot == nullptr && spec.robot == HardwareSpec::Robot::kUr) {
    ur_ = std::make_unique<hw::UrRingRobot>(Ur5Client(spec.ur_ip, spec.ur_port));
    robot = ur_.get();
  }
  if (robot == nullptr) {
    servo_.emplace(ServoFor(scenario), Eigen::Isometry3d::Identity());
    robot = &*servo_;
    if (twin_) hardware_.ring = &*servo_;
    if (spec.bus == HardwareSpec::Bus::kLoopback) {
      loopback_robot_ = std::make_unique<LockstepUrRobot>(&*servo_);
      robot = loopback_robot_.get();
    } else if (spec.robot == HardwareSpec::Robot::kInProcessUr5) {
      in_process_ur5_ =
          std::make_unique<sim::InProcessUr5>(&*servo_, LockstepArm(), Ur5Client("", 0));
      robot = in_process_ur5_.get();
    }
  }
  hardware_.bus = bus;
  hardware_.robot = robot;
}

void WalkBackends::Record(const std::filesystem::path& path) {
  recorder_ = std::make_unique<hw::RawLogWriter>(path);
  recording_bus_ = std::make_unique<hw::RecordingBus>(hardware_.bus, recorder_.get());
  recording_robot_ = std::make_unique<hw::RecordingRobot>(hardware_.robot, recorder_.get());
  hardware_.bus = recording_bus_.get();
  hardware_.robot = recording_robot_.get();
}

}  // namespace pettwin::app
