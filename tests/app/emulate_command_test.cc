// `pettwin emulate fpga` end to end: the CLI in a child process, read over loopback by the FPGA
// client, stopped by a signal.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <string>

#include "cli_runner.h"
#include "pettwin/hw/fpga_udp_bus.h"
#include "pettwin/hw/ur_realtime.h"

namespace pettwin::app {
namespace {

using testing::RunPettwin;

// The CLI with `args` in a child whose stdout comes back through a pipe.
class Child {
 public:
  explicit Child(const std::vector<std::string>& args) {
    std::vector<char*> argv = {const_cast<char*>(PETTWIN_CLI)};
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    int pipe_fds[2];
    EXPECT_EQ(::pipe(pipe_fds), 0);
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(pipe_fds[1], 1);
      const int null = ::open("/dev/null", O_WRONLY);
      ::dup2(null, 2);
      ::execv(PETTWIN_CLI, argv.data());
      ::_exit(127);
    }
    ::close(pipe_fds[1]);
    out_ = pipe_fds[0];
  }
  ~Child() {
    if (pid_ > 0 && !waited_) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    ::close(out_);
  }

  // What the child has written, up to and including the first line holding `marker`, or all of
  // it once `marker` shows or the child closes its output or 30 s pass.
  std::string ReadUntil(const std::string& marker) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (text_.find(marker) == std::string::npos && std::chrono::steady_clock::now() < deadline) {
      pollfd fd{.fd = out_, .events = POLLIN, .revents = 0};
      if (::poll(&fd, 1, 100) <= 0) continue;
      char buffer[512];
      const ssize_t n = ::read(out_, buffer, sizeof(buffer));
      if (n <= 0) break;
      text_.append(buffer, static_cast<std::size_t>(n));
    }
    return text_;
  }

  int Stop(int signal_number) {
    ::kill(pid_, signal_number);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    waited_ = true;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

 private:
  pid_t pid_ = -1;
  int out_ = -1;
  bool waited_ = false;
  std::string text_;
};

TEST(EmulateCommand, ServesTheTwinUntilSignalledAndCounts) {
  Child child({"emulate", "fpga", "--board-id", "3", "--set", "drop_probability=0"});
  const std::string marker = "listening on 127.0.0.1:";
  const std::string banner = child.ReadUntil(marker);
  const std::size_t at = banner.find(marker);
  ASSERT_NE(at, std::string::npos) << banner;
  const int port = std::stoi(banner.substr(at + marker.size()));
  ASSERT_GT(port, 0);

  hw::FpgaUdpOptions options;
  options.board_ip = "127.0.0.1";
  options.port = static_cast<std::uint16_t>(port);
  options.board_id = 3;
  options.reply_timeout_s = 0.5;
  hw::FpgaUdpBus client(options);
  ASSERT_EQ(client.Open(), hw::BusStatus::kOk) << client.last_error();
  EXPECT_TRUE(client.index_latch());
  hw::EncoderFrame frame;
  for (int k = 0; k < 50; ++k) {
    ASSERT_EQ(client.Read(k * 1e-3, &frame), hw::BusStatus::kOk) << k;
    // Static at the nominal pose: the counters stay where they powered up.
    for (int c = 0; c < 6; ++c) EXPECT_EQ(frame.counts[static_cast<std::size_t>(c)], 0);
  }
  EXPECT_EQ(client.Preload(0, 1234), hw::BusStatus::kOk);
  ASSERT_EQ(client.Read(0.05, &frame), hw::BusStatus::kOk);
  EXPECT_EQ(frame.counts[0], 1234);

  EXPECT_EQ(child.Stop(SIGINT), kExitOk);
  const std::string all = child.ReadUntil("faults injected");
  EXPECT_NE(all.find("block reads 51 (real-time 51)"), std::string::npos) << all;
  EXPECT_NE(all.find("preloads 1"), std::string::npos) << all;
  EXPECT_NE(all.find("dropped 0"), std::string::npos) << all;
}

TEST(EmulateCommand, BadOptionsAreRefusedBeforeServing) {
  auto result = RunPettwin({"emulate", "fpga", "--drop", "0.6", "--corrupt", "0.6"});
  EXPECT_EQ(result.exit_code, kExitBadInput);
  EXPECT_NE(result.err.find("must not exceed 1"), std::string::npos) << result.err;
  result = RunPettwin({"emulate", "fpga", "--drop", "-1"});
  EXPECT_EQ(result.exit_code, kExitBadInput);
  EXPECT_NE(result.err.find("drop must be a probability"), std::string::npos) << result.err;
  result = RunPettwin({"emulate", "ur5"});
  EXPECT_EQ(result.exit_code, kExitBadInput);
  result = RunPettwin({"emulate", "fpga", "--set", "nokey=1"});
  EXPECT_EQ(result.exit_code, kExitBadInput);
  EXPECT_NE(result.err.find("nokey"), std::string::npos) << result.err;
}

TEST(EmulateCommand, ServesTheRingRobotAsAUr5UntilSignalled) {
  Child child({"emulate", "ur", "--size", "1060", "--rate", "125"});
  const std::string marker = "listening on 127.0.0.1:";
  const std::string banner = child.ReadUntil(marker);
  const std::size_t at = banner.find(marker);
  ASSERT_NE(at, std::string::npos) << banner;
  const int port = std::stoi(banner.substr(at + marker.size()));
  ASSERT_GT(port, 0);
  EXPECT_NE(banner.find("1060-byte messages at 125 Hz"), std::string::npos) << banner;
  // The base pose the banner gives, p[x, y, z, rx, ry, rz].
  const std::size_t base_at = banner.find("base at p[");
  ASSERT_NE(base_at, std::string::npos) << banner;
  hw::UrPose base;
  std::size_t next = base_at + std::string("base at p[").size();
  for (int i = 0; i < 6; ++i) {
    std::size_t used = 0;
    base[i] = std::stod(banner.substr(next), &used);
    next += used + 2;  // ", "
  }

  hw::UrRingRobotOptions options;
  options.client.robot_ip = "127.0.0.1";
  options.client.port = static_cast<std::uint16_t>(port);
  options.client.timeout_s = 0.5;
  options.X_world_base = hw::FromUrPose(base);
  hw::UrRingRobot robot(options);
  ASSERT_EQ(robot.Open(), hw::RobotStatus::kOk) << robot.client().last_error();
  Eigen::Isometry3d X_world_ring;
  ASSERT_EQ(robot.Read(0, &X_world_ring), hw::RobotStatus::kOk);
  // The ring starts at the world origin.
  EXPECT_LT(X_world_ring.translation().norm(), 1e-9);
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
  target.translation() = Eigen::Vector3d(0.001, 0, 0);
  ASSERT_EQ(robot.Command(0, target), hw::RobotStatus::kOk);
  // After the servo's latency the ring gets there.
  bool arrived = false;
  for (int k = 0; k < 500 && !arrived; ++k) {
    ASSERT_TRUE(robot.client().WaitForState(1));
    ASSERT_EQ(robot.Read(0, &X_world_ring), hw::RobotStatus::kOk);
    arrived = (X_world_ring.translation() - target.translation()).norm() < 1e-6;
  }
  EXPECT_TRUE(arrived);
  robot.Stop(0);
  robot.client().WaitForState(1);
  robot.Close();

  EXPECT_EQ(child.Stop(SIGINT), kExitOk);
  const std::string all = child.ReadUntil("faults injected");
  EXPECT_NE(all.find("servoj 1, stops 1"), std::string::npos) << all;
  EXPECT_NE(all.find("errors 0"), std::string::npos) << all;
  EXPECT_NE(all.find("split 0, oversize 0"), std::string::npos) << all;
}

TEST(EmulateCommand, UrOptionsAreCheckedBeforeServing) {
  auto result = RunPettwin({"emulate", "ur", "--size", "1000"});
  EXPECT_EQ(result.exit_code, kExitBadInput);
  result = RunPettwin({"emulate", "ur", "--split", "1.5"});
  EXPECT_EQ(result.exit_code, kExitBadInput);
  EXPECT_NE(result.err.find("split must be a probability"), std::string::npos) << result.err;
  result = RunPettwin({"emulate", "ur", "--rate", "0"});
  EXPECT_EQ(result.exit_code, kExitBadInput);
  EXPECT_NE(result.err.find("rate"), std::string::npos) << result.err;
  result = RunPettwin({"emulate", "ur", "--drop", "0.1"});
  EXPECT_EQ(result.exit_code, kExitBadInput);
  EXPECT_NE(result.err.find("--drop applies to fpga only"), std::string::npos) << result.err;
  result = RunPettwin({"emulate", "fpga", "--split", "0.1"});
  EXPECT_EQ(result.exit_code, kExitBadInput);
  EXPECT_NE(result.err.find("--split applies to ur only"), std::string::npos) << result.err;
}

}  // namespace
}  // namespace pettwin::app
