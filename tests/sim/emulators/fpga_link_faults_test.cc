// The FPGA client against the emulator over loopback when the link misbehaves: each injected
// fault counted by the client, a board that stops answering, a board that is gone.
#include <gtest/gtest.h>

#include <memory>

#include "fpga_emulator_fixture.h"

namespace pettwin::sim {
namespace {

struct FaultRun {
  hw::LinkHealth client;
  FpgaEmulatorStats board;
  int ok = 0;
};

class FpgaFaultTest : public FpgaEmulatorTest {
 protected:
  // `reads` stepped reads against a board with `faults` (after a clean identification), at least
  // 1 ms apart so that a delayed reply comes due a few requests later, however late the machine
  // runs (more than 63 later its label would be taken again); each delivered frame's timestamp
  // is checked against the time it was read at. In lock step every reply is sent, or withheld,
  // before the client waits for it, so the short reply timeout decides nothing.
  FaultRun Run(FpgaFaults faults, int reads) {
    auto bus = Bus();
    double t = 0;
    FpgaEmulator emulator(bus.get(), FpgaEmulatorOptions{}, [&t] { return t; });
    hw::FpgaUdpOptions client_options = Client(emulator);
    client_options.reply_timeout_s = 2e-3;  // what is withheld costs 2 ms
    hw::FpgaUdpBus client(client_options);
    FaultRun run;
    EXPECT_EQ(OpenStepped(&client, &emulator), hw::BusStatus::kOk) << client.last_error();
    EXPECT_EQ(client.health().timeouts + client.health().late, 0u);
    emulator.SetFaults(faults);
    // Board time counts from the real-time read before the first frame.
    double origin_s = -1;
    for (int k = 1; k <= reads; ++k) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      t = k * 1e-3;
      hw::EncoderFrame frame;
      const hw::BusStatus status = ReadStepped(&client, &emulator, t, &frame);
      if (status == hw::BusStatus::kOk) {
        ++run.ok;
        EXPECT_EQ(frame.sequence, static_cast<std::uint64_t>(k - 1));
        if (origin_s < 0) origin_s = t - 1e-3;
        EXPECT_NEAR(frame.timestamp_s, t - origin_s, 1e-7) << k;
      } else {
        EXPECT_TRUE(status == hw::BusStatus::kTimeout || status == hw::BusStatus::kLinkError)
            << hw::ToString(status);
      }
    }
    // Let every delayed reply come due and be sent, then drain them with one more request.
    std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(faults.delay_ms + 1));
    emulator.ServeOne(0);
    client.BeginRead(t);
    run.client = client.health();
    run.board = emulator.stats();
    return run;
  }
};

TEST_F(FpgaFaultTest, EachInjectedFaultIsCountedByTheClient) {
  constexpr int kReads = 400;
  FpgaFaults faults;
  faults.seed = 11;
  faults.delay_ms = 3;

  faults.drop = 0.2;
  FaultRun run = Run(faults, kReads);
  EXPECT_GT(run.board.dropped, 40u);
  EXPECT_EQ(run.client.timeouts, run.board.dropped);
  EXPECT_EQ(run.client.malformed + run.client.late, 0u);
  faults.drop = 0;

  faults.truncate = 0.2;
  run = Run(faults, kReads);
  EXPECT_GT(run.board.truncated, 40u);
  EXPECT_EQ(run.client.malformed, run.board.truncated);
  EXPECT_EQ(run.client.timeouts + run.client.late, 0u);
  faults.truncate = 0;

  faults.corrupt = 0.2;
  run = Run(faults, kReads);
  EXPECT_GT(run.board.corrupted, 40u);
  EXPECT_EQ(run.client.malformed, run.board.corrupted);
  EXPECT_EQ(run.client.timeouts + run.client.late, 0u);
  faults.corrupt = 0;

  faults.delay = 0.2;
  run = Run(faults, kReads);
  EXPECT_GT(run.board.delayed, 40u);
  EXPECT_EQ(run.client.timeouts, run.board.delayed);
  EXPECT_EQ(run.client.late, run.board.delayed);
  EXPECT_EQ(run.client.malformed, 0u);
  faults.delay = 0;

  faults.reorder = 0.2;
  run = Run(faults, kReads);
  EXPECT_GT(run.board.reordered, 40u);
  EXPECT_EQ(run.client.timeouts, run.board.reordered);
  // A reply still held at the end was never sent.
  EXPECT_LE(run.client.late, run.board.reordered);
  EXPECT_GE(run.client.late + 1, run.board.reordered);
  EXPECT_EQ(run.client.malformed, 0u);
  faults.reorder = 0;

  // All at once: every datagram sent is accepted, late or malformed, and every read that
  // delivered nothing is a timeout or a malformed reply.
  faults = FpgaFaults{.drop = 0.05,
                      .truncate = 0.05,
                      .corrupt = 0.05,
                      .delay = 0.05,
                      .delay_ms = 3,
                      .reorder = 0.05,
                      .stop_after = -1,
                      .seed = 12};
  run = Run(faults, kReads);
  EXPECT_EQ(run.client.frames, static_cast<std::uint64_t>(run.ok));
  // The identification replies accepted are no frames.
  EXPECT_EQ(run.client.frames + kIdentifyReads + run.client.late + run.client.malformed,
            run.board.replies);
  EXPECT_EQ(run.client.dropped, kReads - run.client.frames);
  EXPECT_EQ(run.client.malformed, run.board.truncated + run.board.corrupted);
  EXPECT_EQ(run.client.timeouts, run.board.dropped + run.board.delayed + run.board.reordered);
  EXPECT_EQ(run.client.timeouts + run.client.malformed + run.client.frames,
            static_cast<std::uint64_t>(kReads));
}

TEST_F(FpgaFaultTest, BoardThatStopsAnsweringTimesOut) {
  auto bus = Bus();
  FpgaEmulatorOptions options;
  options.faults.stop_after = kIdentifyReads + 10;
  FpgaEmulator emulator(bus.get(), options);
  hw::FpgaUdpBus client(Client(emulator));
  ASSERT_EQ(OpenStepped(&client, &emulator), hw::BusStatus::kOk) << client.last_error();
  hw::EncoderFrame frame;
  for (int k = 0; k < 10; ++k) {
    ASSERT_EQ(ReadStepped(&client, &emulator, k * 1e-3, &frame), hw::BusStatus::kOk);
  }
  for (int k = 10; k < 15; ++k) {
    EXPECT_EQ(ReadStepped(&client, &emulator, k * 1e-3, &frame), hw::BusStatus::kTimeout);
  }
  EXPECT_EQ(client.health().frames, 10u);
  EXPECT_EQ(client.health().timeouts, 5u);
  EXPECT_EQ(client.health().dropped, 5u);
  EXPECT_EQ(emulator.stats().unanswered, 5u);
}

TEST_F(FpgaEmulatorTest, GoneBoardIsALinkError) {
  auto bus = Bus();
  auto emulator = std::make_unique<FpgaEmulator>(bus.get(), FpgaEmulatorOptions{});
  emulator->Start();
  hw::FpgaUdpBus client(Client(*emulator));
  ASSERT_EQ(client.Open(), hw::BusStatus::kOk) << client.last_error();
  emulator.reset();
  hw::EncoderFrame frame;
  const hw::BusStatus status = client.Read(0, &frame);
  EXPECT_TRUE(status == hw::BusStatus::kLinkError || status == hw::BusStatus::kTimeout)
      << hw::ToString(status);
  EXPECT_EQ(client.health().timeouts, 1u);
}

}  // namespace
}  // namespace pettwin::sim
