// The UR real-time client against the loopback UR emulator: poses, commands, stop, faults, and
// the lockstep mode's determinism.
#include "pettwin/sim/ur_emulator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "pettwin/hw/ur_realtime.h"
#include "pettwin/sim/ring_robot_model.h"

namespace pettwin::sim {
namespace {

// The ring's pose on the flange: 80 mm out along the flange's axis, turned a little.
Eigen::Isometry3d FlangeRing() {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(0.01, -0.02, 0.08);
  X.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  return X;
}

double PoseError(const Eigen::Isometry3d& A, const Eigen::Isometry3d& B) {
  return std::max((A.translation() - B.translation()).norm(),
                  Eigen::AngleAxisd(A.linear().transpose() * B.linear()).angle());
}

// A UR5 servo carrying the ring, its emulator, and a UrRingRobot client pointed at it, served in
// lockstep from the test's thread.
struct Loop {
  explicit Loop(UrFaults faults = {}, std::size_t message_bytes = 1116) {
    UrEmulatorOptions options;
    options.message_bytes = message_bytes;
    options.X_flange_ring = FlangeRing();
    // The base where the seed joints put the ring at the world origin.
    options.X_world_base =
        (hw::UrForward(hw::Ur(hw::UrModel::kUr5), options.q_seed) * options.X_flange_ring)
            .inverse();
    options.faults = faults;
    emulator = std::make_unique<UrEmulator>(&servo, options);
    robot_options.client.robot_ip = "127.0.0.1";
    robot_options.client.port = emulator->port();
    robot_options.client.timeout_s = 0.05;
    robot_options.client.wait_for_first_state = false;
    robot_options.X_world_base = options.X_world_base;
    robot_options.X_flange_ring = options.X_flange_ring;
    robot = std::make_unique<hw::UrRingRobot>(robot_options);
  }
  void Connect() {
    ASSERT_EQ(robot->Open(), hw::RobotStatus::kOk) << robot->client().last_error();
    ASSERT_TRUE(emulator->Accept(1));
  }
  // One cycle at `t`: the emulator publishes, the client reads it.
  hw::RobotStatus Cycle(double t, Eigen::Isometry3d* X) {
    if (emulator->Publish(t)) robot->client().WaitForState(1);
    return robot->Read(t, X);
  }

  SimRingRobot servo{Ur5RingServo(), Eigen::Isometry3d::Identity()};
  std::unique_ptr<UrEmulator> emulator;
  hw::UrRingRobotOptions robot_options;
  std::unique_ptr<hw::UrRingRobot> robot;
};

Eigen::Isometry3d Moved(double x, double y, double z, double angle) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(x, y, z);
  X.linear() = Eigen::AngleAxisd(angle, Eigen::Vector3d(0, 1, 1).normalized()).toRotationMatrix();
  return X;
}

TEST(UrEmulator, TheClientSeesTheServosPoseAndMovesIt) {
  Loop loop;
  loop.Connect();
  const Eigen::Isometry3d target = Moved(0.02, -0.01, 0.015, 0.05);
  Eigen::Isometry3d X;
  for (int k = 0; k <= 500; ++k) {
    const double t = 0.004 * k;
    ASSERT_EQ(loop.Cycle(t, &X), hw::RobotStatus::kOk) << k;
    EXPECT_LT(PoseError(X, loop.servo.X_world_ring()), 1e-12) << k;
    // The joints in the stream are the inverse kinematics of the flange the pose says.
    const hw::UrState& state = loop.robot->client().latest();
    EXPECT_EQ(state.q_actual, loop.emulator->last_state().q_actual);
    EXPECT_LT(PoseError(hw::UrForward(hw::Ur(hw::UrModel::kUr5), state.q_actual),
                        hw::FromUrPose(state.tool_vector_actual)),
              1e-12);
    if (k == 10) {
      ASSERT_EQ(loop.robot->Command(t, target), hw::RobotStatus::kOk);
      ASSERT_TRUE(loop.emulator->ServeCommands(1, loop.robot->commands_sent()));
    }
    if (k == 11) {
      // The joints went through the script text exactly.
      EXPECT_EQ(state.q_target, loop.robot->last_command());
    }
  }
  EXPECT_LT(PoseError(loop.servo.X_world_ring(), target), 1e-6);
  EXPECT_LT(PoseError(X, target), 1e-6);
  const UrEmulatorStats stats = loop.emulator->stats();
  EXPECT_EQ(stats.servoj, 1u);
  EXPECT_EQ(stats.messages, 501u);
  EXPECT_EQ(stats.script_errors, 0u);
  const hw::UrLinkHealth health = loop.robot->client().health();
  EXPECT_EQ(health.messages, 501u);
  EXPECT_EQ(health.malformed, 0u);
  EXPECT_EQ(health.scripts_sent, 1u);
}

TEST(UrEmulator, StopBrakesTheServoAndTheClientRefusesLaterCommands) {
  Loop loop;
  loop.Connect();
  Eigen::Isometry3d X;
  ASSERT_EQ(loop.Cycle(0, &X), hw::RobotStatus::kOk);
  ASSERT_EQ(loop.robot->Command(0, Moved(0.05, 0, 0, 0)), hw::RobotStatus::kOk);
  ASSERT_TRUE(loop.emulator->ServeCommands(1, 1));
  for (int k = 1; k <= 30; ++k) loop.Cycle(0.004 * k, &X);  // past the latency: moving
  EXPECT_GT(X.translation().x(), 0);
  loop.robot->Stop(0.12);
  ASSERT_TRUE(loop.emulator->ServeCommands(1, 2));
  EXPECT_TRUE(loop.servo.stopped());
  EXPECT_EQ(loop.emulator->stats().stops, 1u);
  EXPECT_EQ(loop.robot->Command(0.25, Moved(0, 0, 0, 0)), hw::RobotStatus::kStopped);
  EXPECT_EQ(loop.robot->client().health().scripts_sent, 2u);
  // It comes to rest short of the target.
  for (int k = 31; k <= 200; ++k) loop.Cycle(0.004 * k, &X);
  const Eigen::Vector3d rest = X.translation();
  loop.Cycle(0.804, &X);
  EXPECT_LT((X.translation() - rest).norm(), 1e-9);
  EXPECT_LT(X.translation().x(), 0.049);
  // Open again: commands go out again.
  loop.Connect();
  ASSERT_EQ(loop.Cycle(0.808, &X), hw::RobotStatus::kOk);
  EXPECT_EQ(loop.robot->Command(0.808, Moved(0, 0, 0, 0)), hw::RobotStatus::kOk);
}

TEST(UrEmulator, AnUnreachablePoseSendsNothing) {
  Loop loop;
  loop.Connect();
  Eigen::Isometry3d X;
  ASSERT_EQ(loop.Cycle(0, &X), hw::RobotStatus::kOk);
  EXPECT_EQ(loop.robot->Command(0, Moved(3, 0, 0, 0)), hw::RobotStatus::kUnreachable);
  EXPECT_EQ(loop.robot->commands_sent(), 0u);
  EXPECT_EQ(loop.robot->client().health().scripts_sent, 0u);
  EXPECT_FALSE(loop.emulator->ServeCommands(0.05, 1));
  EXPECT_EQ(loop.emulator->stats().script_lines, 0u);
}

TEST(UrEmulator, AStalledStreamTimesOut) {
  UrFaults faults;
  faults.stall_after = 5;
  Loop loop(faults);
  loop.Connect();
  Eigen::Isometry3d X;
  for (int k = 0; k < 5; ++k) ASSERT_EQ(loop.Cycle(0.002 * k, &X), hw::RobotStatus::kOk);
  // Within the timeout of the last message the pose holds; after it, timeouts.
  EXPECT_FALSE(loop.emulator->Publish(0.010));
  EXPECT_EQ(loop.robot->Read(0.010 + 0.04, &X), hw::RobotStatus::kOk);
  EXPECT_EQ(loop.robot->Read(0.008 + 0.051, &X), hw::RobotStatus::kTimeout);
  EXPECT_FALSE(loop.robot->client().WaitForState(0.02));
  EXPECT_EQ(loop.robot->client().health().timeouts, 2u);
  EXPECT_EQ(loop.robot->client().health().messages, 5u);
  EXPECT_EQ(loop.emulator->stats().withheld, 1u);
  EXPECT_EQ(loop.robot->client().health().disconnects, 0u);
}

TEST(UrEmulator, AClosedConnectionIsDetected) {
  UrFaults faults;
  faults.close_after = 3;
  Loop loop(faults);
  loop.Connect();
  Eigen::Isometry3d X;
  for (int k = 0; k < 3; ++k) ASSERT_EQ(loop.Cycle(0.002 * k, &X), hw::RobotStatus::kOk);
  EXPECT_FALSE(loop.emulator->Publish(0.006));
  EXPECT_EQ(loop.emulator->stats().closed_by_fault, 1u);
  EXPECT_FALSE(loop.robot->client().WaitForState(1));
  EXPECT_EQ(loop.robot->Read(0.006, &X), hw::RobotStatus::kLinkError);
  EXPECT_EQ(loop.robot->Command(0.006, X), hw::RobotStatus::kLinkError);
  EXPECT_EQ(loop.robot->client().health().disconnects, 1u);
  EXPECT_EQ(loop.robot->client().health().messages, 3u);
  // Reconnecting gets a fresh stream.
  loop.Connect();
  EXPECT_EQ(loop.Cycle(0.008, &X), hw::RobotStatus::kOk);
}

TEST(UrEmulator, AnOversizeSizeFieldBreaksTheLink) {
  UrFaults faults;
  faults.oversize = 1;
  Loop loop(faults);
  loop.Connect();
  Eigen::Isometry3d X;
  EXPECT_TRUE(loop.emulator->Publish(0));
  EXPECT_FALSE(loop.robot->client().WaitForState(1));
  EXPECT_EQ(loop.robot->Read(0, &X), hw::RobotStatus::kLinkError);
  const hw::UrLinkHealth health = loop.robot->client().health();
  EXPECT_EQ(health.malformed, 1u);
  EXPECT_EQ(health.disconnects, 1u);
  EXPECT_EQ(health.messages, 0u);
  EXPECT_NE(loop.robot->client().last_error().find("4097"), std::string::npos)
      << loop.robot->client().last_error();
  EXPECT_EQ(loop.emulator->stats().oversize, 1u);
}

TEST(UrEmulator, SplitMessagesArriveWhole) {
  UrFaults faults;
  faults.split = 1;
  for (const std::size_t size : {std::size_t{1060}, std::size_t{1116}}) {
    Loop loop(faults, size);
    loop.Connect();
    Eigen::Isometry3d X;
    for (int k = 0; k < 200; ++k) {
      ASSERT_EQ(loop.Cycle(0.002 * k, &X), hw::RobotStatus::kOk);
      EXPECT_LT(PoseError(X, loop.servo.X_world_ring()), 1e-12);
    }
    EXPECT_EQ(loop.emulator->stats().split, 200u);
    EXPECT_EQ(loop.robot->client().health().messages, 200u);
    EXPECT_EQ(loop.robot->client().health().malformed, 0u);
  }
}

TEST(UrEmulator, MalformedAndUnsupportedScriptLinesAreCountedAndIgnored) {
  Loop loop;
  loop.Connect();
  Eigen::Isometry3d X;
  ASSERT_EQ(loop.Cycle(0, &X), hw::RobotStatus::kOk);
  hw::UrRealtimeClient& client = loop.robot->client();
  const std::vector<std::string> bad = {
      "servoj([1,2,3],0,0,0.008,0.1,300)",
      "servoj([1,2,3,4,5,nan],0,0,0.008,0.1,300)",
      "servoj([0,0,0,0,0,0],0,0,0.008,0.1,300) trailing",
      "servoj 1",
      "stopj()",
      "stopj(-1)",
      "foo(1)",
      "\x01\x02garbage",
      "",
  };
  for (const std::string& line : bad) ASSERT_EQ(client.SendScript(line), hw::RobotStatus::kOk);
  ASSERT_EQ(client.SendScript("movel(p[0.1,0.2,0.3,0,0,0],1.2,0.25)"), hw::RobotStatus::kOk);
  ASSERT_EQ(client.SendScript("speedl([0,0,0.1,0,0,0],0.5,0.1)"), hw::RobotStatus::kOk);
  ASSERT_TRUE(loop.emulator->ServeCommands(1, bad.size() + 2));
  const UrEmulatorStats stats = loop.emulator->stats();
  EXPECT_EQ(stats.script_errors, bad.size());
  EXPECT_EQ(stats.unsupported, 2u);
  EXPECT_EQ(stats.servoj, 0u);
  EXPECT_EQ(stats.stops, 0u);
  EXPECT_FALSE(loop.emulator->last_script_error().empty());
  EXPECT_FALSE(loop.servo.stopped());
  for (int k = 1; k < 100; ++k) ASSERT_EQ(loop.Cycle(0.004 * k, &X), hw::RobotStatus::kOk);
  EXPECT_LT(X.translation().norm(), 1e-12);  // nothing moved it
}

TEST(UrEmulator, ANewConnectionReplacesTheOld) {
  Loop loop;
  loop.Connect();
  Eigen::Isometry3d X;
  ASSERT_EQ(loop.Cycle(0, &X), hw::RobotStatus::kOk);
  hw::UrRingRobot second(loop.robot_options);
  ASSERT_EQ(second.Open(), hw::RobotStatus::kOk);
  ASSERT_TRUE(loop.emulator->Accept(1));
  EXPECT_EQ(loop.emulator->stats().replaced, 1u);
  EXPECT_TRUE(loop.emulator->Publish(0.002));
  ASSERT_TRUE(second.client().WaitForState(1));
  EXPECT_EQ(second.Read(0.002, &X), hw::RobotStatus::kOk);
  EXPECT_FALSE(loop.robot->client().WaitForState(0.5));
  EXPECT_EQ(loop.robot->Read(0.002, &X), hw::RobotStatus::kLinkError);
}

TEST(UrEmulator, TheEmulatorGoingAwayIsADisconnect) {
  Loop loop;
  loop.Connect();
  Eigen::Isometry3d X;
  ASSERT_EQ(loop.Cycle(0, &X), hw::RobotStatus::kOk);
  loop.emulator.reset();
  EXPECT_FALSE(loop.robot->client().WaitForState(1));
  EXPECT_EQ(loop.robot->Read(0.002, &X), hw::RobotStatus::kLinkError);
  EXPECT_EQ(loop.robot->client().health().disconnects, 1u);
}

// Every state the client decoded, in order, for one lockstep run with commands and faults.
std::vector<hw::UrState> LockstepRun() {
  UrFaults faults;
  faults.split = 0.5;
  faults.seed = 77;
  Loop loop(faults);
  loop.Connect();
  std::vector<hw::UrState> states;
  Eigen::Isometry3d X;
  for (int k = 0; k < 300; ++k) {
    const double t = 0.002 * k;
    EXPECT_EQ(loop.Cycle(t, &X), hw::RobotStatus::kOk);
    states.push_back(loop.robot->client().latest());
    if (k % 10 == 0) {
      EXPECT_EQ(loop.robot->Command(t, Moved(0.01 * std::sin(t), 0.005, 0, 0.02 * t)),
                hw::RobotStatus::kOk);
      EXPECT_TRUE(loop.emulator->ServeCommands(1, loop.robot->commands_sent()));
    }
  }
  return states;
}

TEST(UrEmulator, LockstepRunsAreIdentical) {
  const std::vector<hw::UrState> first = LockstepRun();
  const std::vector<hw::UrState> second = LockstepRun();
  ASSERT_EQ(first.size(), second.size());
  for (std::size_t k = 0; k < first.size(); ++k) {
    EXPECT_EQ(first[k].controller_time_s, second[k].controller_time_s);
    EXPECT_EQ(first[k].q_actual, second[k].q_actual) << k;
    EXPECT_EQ(first[k].q_target, second[k].q_target) << k;
    EXPECT_EQ(first[k].qd_actual, second[k].qd_actual) << k;
    EXPECT_EQ(first[k].tool_vector_actual, second[k].tool_vector_actual) << k;
    EXPECT_EQ(first[k].messages, second[k].messages);
  }
  // The servo moved: the streams are not trivially equal.
  EXPECT_NE(first.front().tool_vector_actual, first.back().tool_vector_actual);
}

TEST(UrEmulator, ServesOnItsOwnThreadAtItsRate) {
  Loop loop;
  loop.robot_options.client.wait_for_first_state = true;
  loop.robot_options.client.timeout_s = 0.5;
  hw::UrRingRobot robot(loop.robot_options);
  loop.emulator->Start();
  ASSERT_EQ(robot.Open(), hw::RobotStatus::kOk) << robot.client().last_error();
  Eigen::Isometry3d X;
  const auto start = std::chrono::steady_clock::now();
  for (int k = 0; k < 50; ++k) ASSERT_TRUE(robot.client().WaitForState(0.5));
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_GT(elapsed_s, 49 / 500.0 * 0.8);  // about 500 Hz, not a burst
  EXPECT_EQ(robot.Read(0, &X), hw::RobotStatus::kOk);
  ASSERT_EQ(robot.Command(0, Moved(0.001, 0, 0, 0)), hw::RobotStatus::kOk);
  for (int k = 0; k < 200 && loop.emulator->stats().servoj == 0; ++k) {
    robot.client().WaitForState(0.5);
  }
  EXPECT_THROW(loop.emulator->Publish(0), std::logic_error);
  loop.emulator->Stop();
  EXPECT_EQ(loop.emulator->stats().servoj, 1u);
  EXPECT_GE(loop.emulator->stats().messages, 50u);
}

TEST(UrEmulator, AsTheUr3ItReportsThePoseSourcesTcp) {
  UrEmulatorOptions options;
  options.model = hw::UrModel::kUr3;
  options.X_flange_tcp.translation() = Eigen::Vector3d(0, 0, 0.12);  // the helmet centre
  const Eigen::Isometry3d X_base_tcp =
      hw::UrForward(hw::Ur(hw::UrModel::kUr3),
                    (hw::UrJoints() << 0.4, -1.2, 1.3, -1.6, -1.4, 0.7).finished()) *
      options.X_flange_tcp;
  bool known = false;
  UrEmulator emulator(
      [&](double, Eigen::Isometry3d* X) {
        *X = X_base_tcp;
        return known;
      },
      options);
  hw::UrClientOptions client;
  client.robot_ip = "127.0.0.1";
  client.port = emulator.port();
  client.model = hw::UrModel::kUr3;
  client.wait_for_first_state = false;
  hw::UrGroundTruth truth(client);
  ASSERT_EQ(truth.Open(), hw::RobotStatus::kOk);
  ASSERT_TRUE(emulator.Accept(1));
  EXPECT_FALSE(emulator.Publish(0));  // the source knows nothing yet
  EXPECT_EQ(emulator.stats().no_pose, 1u);
  known = true;
  ASSERT_TRUE(emulator.Publish(0.008));
  ASSERT_TRUE(truth.client().WaitForState(1));
  Eigen::Isometry3d X_ring_helmet;
  EXPECT_FALSE(truth.HelmetPose(0.008, &X_ring_helmet));  // not registered
  Eigen::Isometry3d X_ring_base = Eigen::Isometry3d::Identity();
  X_ring_base.translation() = Eigen::Vector3d(0.4, 0.1, -0.2);
  truth.SetRegistration(X_ring_base);
  ASSERT_TRUE(truth.HelmetPose(0.008, &X_ring_helmet));
  EXPECT_LT(PoseError(X_ring_helmet, X_ring_base * X_base_tcp), 1e-12);
  // The joints are the flange's, behind the TCP.
  const hw::UrState& state = truth.client().latest();
  EXPECT_LT(
      PoseError(hw::UrForward(hw::Ur(hw::UrModel::kUr3), state.q_actual) * options.X_flange_tcp,
                X_base_tcp),
      1e-12);
  // Stale after the timeout.
  EXPECT_FALSE(truth.HelmetPose(0.008 + 0.2, &X_ring_helmet));
  EXPECT_EQ(truth.client().health().timeouts, 1u);
}

TEST(UrEmulator, RefusesBadOptions) {
  SimRingRobot servo(Ur5RingServo(), Eigen::Isometry3d::Identity());
  UrEmulatorOptions options;
  options.message_bytes = 1044;
  EXPECT_THROW((UrEmulator{&servo, options}), std::invalid_argument);
  options = {};
  options.rate_hz = 0;
  EXPECT_THROW((UrEmulator{&servo, options}), std::invalid_argument);
  options = {};
  options.faults.split = 2;
  EXPECT_THROW((UrEmulator{&servo, options}), std::invalid_argument);
  EXPECT_THROW((UrEmulator{static_cast<hw::RingRobot*>(nullptr), UrEmulatorOptions{}}),
               std::invalid_argument);
}

}  // namespace
}  // namespace pettwin::sim
