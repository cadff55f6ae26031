#include "pettwin/sim/ur_emulator.h"

#include <netinet/tcp.h>
#include <sys/socket.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace pettwin::sim {
namespace {

bool Probability(double p) { return std::isfinite(p) && p >= 0 && p <= 1; }

// The controller's codes: robot mode RUNNING, safety mode NORMAL, program state stopped or
// playing.
constexpr double kRobotModeRunning = 7;
constexpr double kSafetyModeNormal = 1;
constexpr double kProgramStopped = 1;
constexpr double kProgramPlaying = 2;

// The longest line kept while waiting for its newline; a longer one is an error.
constexpr std::size_t kMaxLineBytes = 4096;
// How long a message may take to go out before the client counts as gone.
constexpr double kSendTimeoutS = 0.5;

using common::PollFor;
using common::SteadyNow;

// A minimal reader of one URScript call: name(args) with numbers and at most one [list].
class CallParser {
 public:
  explicit CallParser(std::string_view text) : text_(text) {}

  std::string_view Name() {
    Skip();
    const std::size_t start = at_;
    while (at_ < text_.size() &&
           (std::isalnum(static_cast<unsigned char>(text_[at_])) != 0 || text_[at_] == '_')) {
      ++at_;
    }
    return text_.substr(start, at_ - start);
  }
  bool Take(char c) {
    Skip();
    if (at_ < text_.size() && text_[at_] == c) {
      ++at_;
      return true;
    }
    return false;
  }
  bool Number(double* value) {
    Skip();
    const char* begin = text_.data() + at_;
    const auto [end, error] = std::from_chars(begin, text_.data() + text_.size(), *value);
    if (error != std::errc() || !std::isfinite(*value)) return false;
    at_ += static_cast<std::size_t>(end - begin);
    return true;
  }
  bool AtEnd() {
    Skip();
    return at_ == text_.size();
  }

 private:
  void Skip() {
    while (at_ < text_.size() && (text_[at_] == ' ' || text_[at_] == '\t' || text_[at_] == '\r')) {
      ++at_;
    }
  }
  std::string_view text_;
  std::size_t at_ = 0;
};

// The arguments of name(...) after the opening parenthesis: an optional leading [list] of
// `list_size` numbers, then numbers, then ')' and the end. False with `why` on anything else.
bool Arguments(CallParser* p, int list_size, std::vector<double>* list, std::vector<double>* args,
               std::string* why) {
  if (list_size > 0) {
    if (!p->Take('[')) {
      *why = "expected '[' and " + std::to_string(list_size) + " joint positions";
      return false;
    }
    for (int i = 0; i < list_size; ++i) {
      double value = 0;
      if ((i > 0 && !p->Take(',')) || !p->Number(&value)) {
        *why = "expected " + std::to_string(list_size) + " finite numbers in the list";
        return false;
      }
      list->push_back(value);
    }
    if (!p->Take(']')) {
      *why = "expected ']' after " + std::to_string(list_size) + " numbers";
      return false;
    }
  }
  while (!p->Take(')')) {
    double value = 0;
    if ((list_size > 0 || !args->empty()) && !p->Take(',')) {
      *why = "expected ',' or ')'";
      return false;
    }
    if (!p->Number(&value)) {
      *why = "expected a finite number";
      return false;
    }
    args->push_back(value);
  }
  if (!p->AtEnd()) {
    *why = "text after ')'";
    return false;
  }
  return true;
}

}  // namespace

bool UrFaults::Valid(std::string* why) const {
  std::string problem;
  if (!Probability(split)) problem = "split must be a probability in [0, 1]";
  if (problem.empty() && !Probability(oversize)) {
    problem = "oversize must be a probability in [0, 1]";
  }
  if (why != nullptr) *why = problem;
  return problem.empty();
}

bool UrEmulatorOptions::Valid(std::string* why) const {
  std::string problem;
  if (message_bytes < hw::kUrMinMessageBytes || message_bytes > hw::kUrMaxMessageBytes) {
    problem = "message size must be " + std::to_string(hw::kUrMinMessageBytes) + ".." +
              std::to_string(hw::kUrMaxMessageBytes) + " bytes (1060 or 1116 as real ones)";
  } else if (!(std::isfinite(rate_hz) && rate_hz > 0 && rate_hz <= 10000)) {
    problem = "rate must be in (0, 10000] Hz (125 on CB3, 500 on e-Series)";
  } else if (!q_seed.allFinite()) {
    problem = "q_seed must be finite";
  } else if (!faults.Valid(&problem)) {
    problem = "faults: " + problem;
  }
  if (why != nullptr) *why = problem;
  return problem.empty();
}

bool ArmForRing(const UrEmulatorOptions& options, const hw::UrParams& params,
                const Eigen::Isometry3d& X_world_ring, const hw::UrJoints& q_near,
                Eigen::Isometry3d* X_base_flange, hw::UrJoints* q) {
  *X_base_flange = options.X_world_base.inverse() * X_world_ring * options.X_flange_ring.inverse();
  if (hw::UrInverseNearest(params, *X_base_flange, q_near, q)) return true;
  *q = q_near;
  return false;
}

Eigen::Isometry3d RingForJoints(const UrEmulatorOptions& options, const hw::UrParams& params,
                                const hw::UrJoints& q) {
  return options.X_world_base * hw::UrForward(params, q) * options.X_flange_ring;
}

InProcessUr5::InProcessUr5(hw::RingRobot* servo, const UrEmulatorOptions& arm,
                           const hw::UrRingRobotOptions& client)
    : servo_(servo), arm_(arm), client_(client), params_(hw::Ur(hw::UrModel::kUr5)) {}

hw::RobotStatus InProcessUr5::Open() {
  have_state_ = false;
  return servo_->Open();
}

hw::RobotStatus InProcessUr5::Read(double now_s, Eigen::Isometry3d* X_world_ring) {
  Eigen::Isometry3d X_servo;
  const hw::RobotStatus status = servo_->Read(now_s, &X_servo);
  if (status != hw::RobotStatus::kOk) return status;
  Eigen::Isometry3d X_base_flange;
  const hw::UrJoints q_near = have_state_ ? q_actual_ : arm_.q_seed;  // a copy: q_actual_ is out
  ArmForRing(arm_, params_, X_servo, q_near, &X_base_flange, &q_actual_);
  have_state_ = true;
  // What the message carries, then what the client makes of it.
  *X_world_ring = hw::RingFromUrReport(client_, hw::ToUrPose(X_base_flange * arm_.X_flange_tcp));
  return hw::RobotStatus::kOk;
}

hw::RobotStatus InProcessUr5::Command(double now_s, const Eigen::Isometry3d& X_world_ring) {
  hw::UrJoints q;
  if (!hw::UrJointsForRing(client_, params_, X_world_ring, q_actual_, &q)) {
    return hw::RobotStatus::kUnreachable;
  }
  last_command_ = q;
  return servo_->Command(now_s, RingForJoints(arm_, params_, q));
}

void InProcessUr5::Stop(double now_s) { servo_->Stop(now_s); }

UrEmulator::UrEmulator(hw::RingRobot* servo, UrEmulatorOptions options,
                       std::function<double()> clock)
    : UrEmulator(servo, PoseSource(), std::move(options), std::move(clock)) {
  if (servo == nullptr) throw std::invalid_argument("UR emulator: no servo");
}

UrEmulator::UrEmulator(PoseSource source, UrEmulatorOptions options, std::function<double()> clock)
    : UrEmulator(nullptr, std::move(source), std::move(options), std::move(clock)) {
  if (!source_) throw std::invalid_argument("UR emulator: no pose source");
}

UrEmulator::UrEmulator(hw::RingRobot* servo, PoseSource source, UrEmulatorOptions options,
                       std::function<double()> clock)
    : servo_(servo),
      source_(std::move(source)),
      options_(std::move(options)),
      params_(hw::Ur(options_.model)),
      clock_(std::move(clock)),
      start_(Clock::now()),
      rng_(options_.faults.seed) {
  std::string why;
  if (!options_.Valid(&why)) throw std::invalid_argument("UR emulator: " + why);
  if (!clock_) {
    clock_ = [start = start_] {
      return std::chrono::duration<double>(Clock::now() - start).count();
    };
  }
  message_.resize(options_.message_bytes);
  std::string error;
  listen_ = common::BindLoopback(SOCK_STREAM, options_.port, &port_, &error);
  if (!listen_.valid()) {
    throw std::runtime_error(
        "UR emulator: cannot listen on 127.0.0.1:" + std::to_string(options_.port) + ": " + error);
  }
  if (servo_ != nullptr && servo_->Open() != hw::RobotStatus::kOk) {
    throw std::runtime_error("UR emulator: the servo did not open");
  }
}

UrEmulator::~UrEmulator() { Stop(); }

void UrEmulator::Start() {
  if (running_) return;
  running_ = true;
  thread_ = std::thread([this] { Serve(); });
}

void UrEmulator::Stop() {
  if (!running_) return;
  wake_.Wake();
  thread_.join();
  wake_.Drain();
  running_ = false;
}

void UrEmulator::Serve() {
  const double period_s = 1 / options_.rate_hz;
  double next_s = SteadyNow();
  while (true) {
    std::array<pollfd, 3> fds{pollfd{.fd = wake_.read_fd(), .events = POLLIN, .revents = 0},
                              pollfd{.fd = listen_.get(), .events = POLLIN, .revents = 0},
                              pollfd{.fd = -1, .events = POLLIN, .revents = 0}};
    {
      const std::lock_guard lock(mutex_);
      fds[2].fd = client_.get();
    }
    PollFor(fds, next_s - SteadyNow());
    if ((fds[0].revents & POLLIN) != 0) return;
    const std::lock_guard lock(mutex_);
    if ((fds[1].revents & POLLIN) != 0) AcceptOne();
    if (client_.valid() && fds[2].fd == client_.get() && fds[2].revents != 0)
      ReadCommands(clock_());
    const double now = SteadyNow();
    if (now >= next_s) {
      PublishLocked(clock_());
      next_s += period_s;
      // Far behind (a stalled machine): start the beat again rather than burst.
      if (next_s < now - period_s) next_s = now + period_s;
    }
  }
}

bool UrEmulator::Accept(double timeout_s) {
  if (running_) throw std::logic_error("UrEmulator::Accept while its thread serves");
  std::array<pollfd, 1> fd{pollfd{.fd = listen_.get(), .events = POLLIN, .revents = 0}};
  if (PollFor(fd, timeout_s) <= 0) return false;
  const std::lock_guard lock(mutex_);
  const std::uint64_t before = stats_.connections;
  AcceptOne();
  return stats_.connections > before;
}

void UrEmulator::AcceptOne() {
  common::OwnedFd accepted(
      ::accept4(listen_.get(), nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC));
  if (!accepted.valid()) return;
  if (client_.valid()) ++stats_.replaced;
  const int one = 1;
  ::setsockopt(accepted.get(), IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
  client_ = std::move(accepted);
  ++stats_.connections;
  sent_on_connection_ = 0;
  lines_.clear();
  // A new connection after stopj starts a new program: the arm takes commands again.
  if (stopped_ && servo_ != nullptr && servo_->Open() == hw::RobotStatus::kOk) stopped_ = false;
}

bool UrEmulator::Publish(double now_s) {
  if (running_) throw std::logic_error("UrEmulator::Publish while its thread serves");
  const std::lock_guard lock(mutex_);
  return PublishLocked(now_s);
}

bool UrEmulator::PublishLocked(double now_s) {
  now_s_ = now_s;
  const hw::UrState previous = state_;
  const Eigen::Isometry3d X_previous = X_base_flange_;
  const hw::UrJoints q_near = have_state_ ? previous.q_actual : options_.q_seed;
  Eigen::Isometry3d X_base_flange;
  hw::UrJoints q = q_near;
  bool reachable = true;
  if (servo_ != nullptr) {
    Eigen::Isometry3d X_world_ring;
    if (servo_->Read(now_s, &X_world_ring) != hw::RobotStatus::kOk) {
      ++stats_.no_pose;
      return false;
    }
    reachable = ArmForRing(options_, params_, X_world_ring, q_near, &X_base_flange, &q);
  } else {
    Eigen::Isometry3d X_base_tcp;
    if (!source_(now_s, &X_base_tcp)) {
      ++stats_.no_pose;
      return false;
    }
    X_base_flange = X_base_tcp * options_.X_flange_tcp.inverse();
    reachable = hw::UrInverseNearest(params_, X_base_flange, q_near, &q);
  }
  if (!reachable) ++stats_.unreachable_poses;
  state_.controller_time_s = now_s;
  state_.q_actual = q;
  state_.q_target = commanded_ ? q_commanded_ : q;
  state_.tool_vector_actual = hw::ToUrPose(X_base_flange * options_.X_flange_tcp);
  const double dt = now_s - previous.controller_time_s;
  if (have_state_ && dt > 0) {
    state_.qd_actual = (q - previous.q_actual) / dt;
    state_.tcp_speed_actual << (X_base_flange.translation() - X_previous.translation()) / dt,
        hw::RotationVectorOf(X_base_flange.linear() * X_previous.linear().transpose()) / dt;
  } else {
    state_.qd_actual.setZero();
    state_.tcp_speed_actual.setZero();
  }
  state_.robot_mode = kRobotModeRunning;
  state_.safety_mode = kSafetyModeNormal;
  state_.program_state = commanded_ && !stopped_ ? kProgramPlaying : kProgramStopped;
  X_base_flange_ = X_base_flange;
  have_state_ = true;
  if (!client_.valid()) return false;
  hw::EncodeUrRealtime(state_, options_.message_bytes, message_);
  return SendMessage(message_);
}

bool UrEmulator::SendMessage(std::span<std::uint8_t> message) {
  const UrFaults& faults = options_.faults;
  if (faults.close_after >= 0 &&
      sent_on_connection_ >= static_cast<std::uint64_t>(faults.close_after)) {
    ++stats_.closed_by_fault;
    client_.Reset();
    return false;
  }
  if (faults.stall_after >= 0 &&
      sent_on_connection_ >= static_cast<std::uint64_t>(faults.stall_after)) {
    ++stats_.withheld;
    return false;
  }
  std::uniform_real_distribution<double> uniform(0, 1);
  if (uniform(rng_) < faults.oversize) {
    ++stats_.oversize;
    const auto size = static_cast<std::uint32_t>(hw::kUrMaxMessageBytes + 1);
    for (std::size_t i = 0; i < 4; ++i)
      message[i] = static_cast<std::uint8_t>(size >> (24 - 8 * i));
  }
  const auto send = [this](std::span<const std::uint8_t> bytes) {
    return common::SendAll(client_.get(), std::as_bytes(bytes), SteadyNow() + kSendTimeoutS) ==
           common::SendStatus::kSent;
  };
  bool sent = true;
  if (uniform(rng_) < faults.split) {
    ++stats_.split;
    // Cut at 1..7 distinct places; every piece is its own write (TCP_NODELAY: its own segment).
    const int cuts = std::uniform_int_distribution<int>(1, 7)(rng_);
    std::vector<std::size_t> at;
    for (int i = 0; i < cuts; ++i) {
      at.push_back(std::uniform_int_distribution<std::size_t>(1, message.size() - 1)(rng_));
    }
    at.push_back(0);
    at.push_back(message.size());
    std::sort(at.begin(), at.end());
    at.erase(std::unique(at.begin(), at.end()), at.end());
    for (std::size_t i = 0; i + 1 < at.size() && sent; ++i) {
      sent = send(std::span<const std::uint8_t>(message).subspan(at[i], at[i + 1] - at[i]));
    }
  } else {
    sent = send(message);
  }
  if (!sent) {
    ++stats_.send_failures;
    client_.Reset();
    return false;
  }
  ++sent_on_connection_;
  ++stats_.messages;
  return true;
}

bool UrEmulator::ServeCommands(double timeout_s, std::uint64_t until_received) {
  if (running_) throw std::logic_error("UrEmulator::ServeCommands while its thread serves");
  const double deadline_s = SteadyNow() + timeout_s;
  while (true) {
    int client = -1;
    {
      const std::lock_guard lock(mutex_);
      if (client_.valid() && !ReadCommands(now_s_)) return stats_.script_lines >= until_received;
      if (stats_.script_lines >= until_received) return true;
      client = client_.get();
    }
    const double remaining_s = deadline_s - SteadyNow();
    if (client < 0 || remaining_s <= 0) return false;
    std::array<pollfd, 1> fd{pollfd{.fd = client, .events = POLLIN, .revents = 0}};
    PollFor(fd, remaining_s);
  }
}

bool UrEmulator::ReadCommands(double now_s) {
  std::array<char, 4096> buffer{};
  while (true) {
    const ssize_t n = ::recv(client_.get(), buffer.data(), buffer.size(), 0);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return true;
    if (n <= 0) {
      ++stats_.client_closed;
      client_.Reset();
      return false;
    }
    lines_.append(buffer.data(), static_cast<std::size_t>(n));
    std::size_t start = 0;
    for (std::size_t end; (end = lines_.find('\n', start)) != std::string::npos; start = end + 1) {
      HandleLine(std::string_view(lines_).substr(start, end - start), now_s);
    }
    lines_.erase(0, start);
    if (lines_.size() > kMaxLineBytes) {
      ++stats_.script_lines;
      ScriptError(lines_, "no newline within " + std::to_string(kMaxLineBytes) + " bytes");
      lines_.clear();
    }
  }
}

void UrEmulator::ScriptError(std::string_view line, const std::string& why) {
  ++stats_.script_errors;
  constexpr std::size_t kShown = 80;
  last_script_error_ = "'" + std::string(line.substr(0, kShown)) +
                       (line.size() > kShown ? "...'" : "'") + ": " + why;
}

void UrEmulator::HandleLine(std::string_view line, double now_s) {
  ++stats_.script_lines;
  CallParser parser(line);
  const std::string name(parser.Name());
  if (name == "movej" || name == "movel" || name == "movep" || name == "movec" ||
      name == "speedj" || name == "speedl" || name == "servoc") {
    ++stats_.unsupported;
    return;
  }
  const bool servoj = name == "servoj";
  const bool stop = name == "stopj" || name == "stopl";
  if (!servoj && !stop) {
    ScriptError(line, name.empty() ? "not a function call" : "unknown function '" + name + "'");
    return;
  }
  std::vector<double> list;
  std::vector<double> args;
  std::string why;
  if (!parser.Take('(')) {
    ScriptError(line, "expected '(' after " + name);
    return;
  }
  if (!Arguments(&parser, servoj ? 6 : 0, &list, &args, &why)) {
    ScriptError(line, why);
    return;
  }
  if (stop) {
    if (args.size() != 1 || !(args[0] > 0)) {
      ScriptError(line, name + " takes one deceleration > 0");
      return;
    }
    ++stats_.stops;
    stopped_ = true;
    if (servo_ != nullptr) servo_->Stop(now_s);
    return;
  }
  // servoj(q, a, v, t, lookahead_time, gain): a and v are ignored by the controller too.
  if (args.size() > 5) {
    ScriptError(line, "servoj takes at most 5 numbers after the joints");
    return;
  }
  ++stats_.servoj;
  if (servo_ == nullptr) {
    ++stats_.unsupported;  // the UR3's pose comes from its source
    return;
  }
  hw::UrJoints q;
  for (int i = 0; i < 6; ++i) q[i] = list[static_cast<std::size_t>(i)];
  const Eigen::Isometry3d X_world_ring = RingForJoints(options_, params_, q);
  if (servo_->Command(now_s, X_world_ring) != hw::RobotStatus::kOk) {
    ++stats_.refused_commands;
    return;
  }
  q_commanded_ = q;
  commanded_ = true;
}

std::uint64_t UrEmulator::commands_received() const {
  const std::lock_guard lock(mutex_);
  return stats_.script_lines;
}

bool UrEmulator::has_client() const {
  const std::lock_guard lock(mutex_);
  return client_.valid();
}

UrEmulatorStats UrEmulator::stats() const {
  const std::lock_guard lock(mutex_);
  return stats_;
}

std::string UrEmulator::last_script_error() const {
  const std::lock_guard lock(mutex_);
  return last_script_error_;
}

hw::UrState UrEmulator::last_state() const {
  const std::lock_guard lock(mutex_);
  return state_;
}

}  // namespace pettwin::sim
