// The FPGA client against the emulator over loopback: the whole hardware path (sockets, codec,
// timeouts) with the twin behind the wire. Link faults: fpga_link_faults_test.cc.
#include "fpga_emulator_fixture.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <thread>

#include "redundant_rig.h"

namespace pettwin::sim {
namespace {
TEST_F(FpgaEmulatorTest, ClientIdentifiesTheEmulatedBoard) {
  auto bus = Bus();
  FpgaEmulatorOptions options;
  options.board_id = 5;
  options.git_desc = 0x1234567Du;
  FpgaEmulator emulator(bus.get(), options);
  EXPECT_NE(emulator.port(), 0);
  emulator.Start();
  hw::FpgaUdpOptions client_options = Client(emulator);
  client_options.board_id = 5;
  hw::FpgaUdpBus client(client_options);
  ASSERT_EQ(client.Open(), hw::BusStatus::kOk) << client.last_error();
  EXPECT_EQ(client.identity().hardware_version, hw::kHardwareDqla);
  EXPECT_EQ(client.identity().firmware_version, 9u);
  EXPECT_EQ(client.identity().fpga_version, hw::FpgaVersion::kV3);
  EXPECT_EQ(client.identity().board_id, 5);
  EXPECT_EQ(client.identity().status_channel_count, 8);
  EXPECT_EQ(client.identity().git_sha, 0x1234567u);
  EXPECT_TRUE(client.identity().index_latch);
  EXPECT_TRUE(client.index_latch());
  EXPECT_EQ(hw::RtBlockBytes(client.layout()), 240u + 32u);
  EXPECT_EQ(client.health().timeouts, 0u);
  emulator.Stop();
  EXPECT_EQ(emulator.stats().quadlet_reads, static_cast<std::uint64_t>(kIdentifyReads));
}

TEST_F(FpgaEmulatorTest, ClientRefusesAnotherBoardAndSaysWhy) {
  struct Case {
    FpgaEmulatorOptions board;
    hw::FpgaUdpOptions client;
    std::string message;
  };
  std::vector<Case> cases(4);
  cases[0].board.hardware_version = hw::kHardwareQla1;
  cases[0].message = "hardware 'QLA1' (0x514C4131); expected 'DQLA' (0x44514C41)";
  cases[1].board.firmware_version = 7;
  cases[1].message = "firmware 7; expected 8 or later";
  cases[2].board.eth_status = 0x80000000u;
  cases[2].message = "FPGA V2";
  cases[3].board.index_latch = false;
  cases[3].client.require_index_latch = true;
  cases[3].message = "no index-latch extension";
  cases.emplace_back();
  cases[4].client.encoder_channels = 6;
  cases[4].message = "8 channels in STATUS and 8 in its real-time layout; expected 6";
  for (Case& c : cases) {
    SCOPED_TRACE(c.message);
    auto bus = Bus();
    FpgaEmulator emulator(bus.get(), c.board);
    emulator.Start();
    c.client.board_ip = "127.0.0.1";
    c.client.port = emulator.port();
    c.client.identify_timeout_s = kThreadedReplyTimeoutS;
    hw::FpgaUdpBus client(c.client);
    EXPECT_EQ(client.Open(), hw::BusStatus::kLinkError);
    EXPECT_NE(client.last_error().find(c.message), std::string::npos) << client.last_error();
    EXPECT_NE(client.last_error().find("127.0.0.1:" + std::to_string(emulator.port())),
              std::string::npos);
    hw::EncoderFrame frame;
    EXPECT_EQ(client.Read(0, &frame), hw::BusStatus::kNotOpen);
  }
}

TEST_F(FpgaEmulatorTest, BoardWithoutTheExtensionIsReadWithoutLatch) {
  auto bus = Bus();
  FpgaEmulatorOptions options;
  options.index_latch = false;
  FpgaEmulator emulator(bus.get(), options);
  hw::FpgaUdpBus client(Client(emulator));
  ASSERT_EQ(OpenStepped(&client, &emulator), hw::BusStatus::kOk) << client.last_error();
  EXPECT_FALSE(client.index_latch());
  EXPECT_EQ(hw::RtBlockBytes(client.layout()), 240u);
  hw::EncoderFrame frame;
  ASSERT_EQ(ReadStepped(&client, &emulator, 0, &frame), hw::BusStatus::kOk);
  for (bool latched : frame.index_latched) EXPECT_FALSE(latched);
}

TEST_F(FpgaEmulatorTest, SteppedFramesEqualTheTwinsBitForBit) {
  // The emulator reads one twin bus; a second, identically seeded bus on the same twin is read
  // at the same times. Both see the helmet move, the index pulses fire and the latches change.
  PlaceIndexPulsesOnTheTrajectory();
  auto served = Bus();
  auto reference = Bus();
  double t = 0;
  FpgaEmulator emulator(served.get(), FpgaEmulatorOptions{}, [&t] { return t; });
  ASSERT_EQ(reference->Open(), hw::BusStatus::kOk);
  hw::FpgaUdpBus client(Client(emulator));
  ASSERT_EQ(OpenStepped(&client, &emulator), hw::BusStatus::kOk) << client.last_error();

  int index_edges = 0;
  hw::EncoderFrame previous;
  for (int k = 1; k <= 1000; ++k) {
    t = k * 1e-3;
    MoveTo(k);
    hw::EncoderFrame wire;
    hw::EncoderFrame truth;
    ASSERT_EQ(ReadStepped(&client, &emulator, t, &wire), hw::BusStatus::kOk) << k;
    ASSERT_EQ(reference->Read(t, &truth), hw::BusStatus::kOk);
    std::string why;
    ASSERT_TRUE(SameFrame(wire, truth, &why)) << "sample " << k << ": " << why;
    EXPECT_EQ(wire.sequence, truth.sequence);
    EXPECT_NEAR(wire.timestamp_s, truth.timestamp_s, 1e-9);
    for (std::size_t c = 0; c < 6; ++c)
      index_edges += wire.index_active[c] != previous.index_active[c];
    previous = wire;
  }
  EXPECT_GE(index_edges, 12);  // every index pulse came and went
  for (std::size_t c = 0; c < 6; ++c) EXPECT_TRUE(previous.index_latched[c]) << c;
  const hw::LinkHealth health = client.health();
  EXPECT_EQ(health.frames, 1000u);
  EXPECT_EQ(health.dropped + health.timeouts + health.malformed + health.late, 0u);
  EXPECT_EQ(client.round_trips_s().size(), 1000u);
}

// Eight strings on all eight channels, with string faults on the two added ones: the wire
// carries every channel and the faulted counts bit for bit.
TEST_F(FpgaEmulatorTest, EightFaultedChannelsCrossTheWireBitForBit) {
  const estimator::RigGeometry rig = testing::EightStringRig();
  RigTwin twin(rig, ChannelParams{}, AsBuiltDeviations::None(8));
  const StringFaultSizes sizes;
  const std::vector<StringFault> faults = {sizes.Fault(StringFaultKind::kSlip, 8, 0.1),
                                           sizes.Fault(StringFaultKind::kSnag, 7, 0.2)};
  const auto bus = [&] {
    return std::make_unique<TwinEncoderBus>(twin, rig, std::vector<EncoderModelParams>(8), 1.5,
                                            SamplingParams{}, 7);
  };
  auto served = bus();
  auto reference = bus();
  auto clean = bus();
  double t = 0;
  FpgaEmulator emulator(served.get(), FpgaEmulatorOptions{}, [&t] { return t; });
  ASSERT_EQ(reference->Open(), hw::BusStatus::kOk);
  ASSERT_EQ(clean->Open(), hw::BusStatus::kOk);
  hw::FpgaUdpBus client(Client(emulator));
  ASSERT_EQ(OpenStepped(&client, &emulator), hw::BusStatus::kOk) << client.last_error();
  served->InjectFaults(faults, 0);
  reference->InjectFaults(faults, 0);
  hw::EncoderFrame wire;
  hw::EncoderFrame truth;
  hw::EncoderFrame fault_free;
  for (int k = 1; k <= 500; ++k) {
    t = k * 1e-3;
    estimator::PoseXyzZyx pose;
    pose.p = Eigen::Vector3d(0.004 * std::sin(2 * common::kPi * t), 0.003 * t, 0);
    twin.SetPoses(Eigen::Isometry3d::Identity(), estimator::ToIsometry(pose));
    ASSERT_EQ(ReadStepped(&client, &emulator, t, &wire), hw::BusStatus::kOk) << k;
    ASSERT_EQ(reference->Read(t, &truth), hw::BusStatus::kOk);
    ASSERT_EQ(clean->Read(t, &fault_free), hw::BusStatus::kOk);
    std::string why;
    ASSERT_TRUE(SameFrame(wire, truth, &why)) << "sample " << k << ": " << why;
  }
  for (int c = 0; c < 8; ++c) EXPECT_NE(wire.counts[c], 0) << "channel " << c;
  EXPECT_EQ(wire.counts[7] - fault_free.counts[7], 60);  // string 8 slipped
  EXPECT_NE(wire.counts[6], fault_free.counts[6]);       // string 7 is held in the snag
  for (int c = 0; c < 6; ++c) EXPECT_EQ(wire.counts[c], fault_free.counts[c]) << "channel " << c;
}

TEST_F(FpgaEmulatorTest, ThreadedReadsEqualWhatTheBusProduced) {
  auto served = Bus();
  auto reference = Bus();
  std::uint64_t clock_calls = 0;
  FpgaEmulator emulator(served.get(), FpgaEmulatorOptions{},
                        [&clock_calls] { return static_cast<double>(++clock_calls) * 1e-3; });
  ASSERT_EQ(reference->Open(), hw::BusStatus::kOk);
  emulator.Start();
  hw::FpgaUdpOptions options = Client(emulator);
  options.reply_timeout_s = kThreadedReplyTimeoutS;
  hw::FpgaUdpBus client(options);
  ASSERT_EQ(client.Open(), hw::BusStatus::kOk) << client.last_error();
  hw::EncoderFrame wire;
  hw::EncoderFrame truth;
  for (int k = 1; k <= 1000; ++k) {
    ASSERT_EQ(client.Read(k * 1e-3, &wire), hw::BusStatus::kOk) << k;
    ASSERT_EQ(reference->Read(k * 1e-3, &truth), hw::BusStatus::kOk);
    std::string why;
    ASSERT_TRUE(SameFrame(wire, truth, &why)) << "sample " << k << ": " << why;
    EXPECT_EQ(wire.sequence, truth.sequence);
    EXPECT_NEAR(wire.timestamp_s, truth.timestamp_s, 1e-9);
  }
  emulator.Stop();
  EXPECT_EQ(client.health().frames, 1000u);
  EXPECT_EQ(emulator.stats().rt_reads, 1000u);
  EXPECT_GT(client.RoundTripQuantile(0.5), 0);
  EXPECT_LE(client.RoundTripQuantile(0.5), client.RoundTripQuantile(0.99));
}

TEST_F(FpgaEmulatorTest, PreloadReachesTheBackingBus) {
  auto bus = Bus();
  FpgaEmulator emulator(bus.get(), FpgaEmulatorOptions{});
  hw::FpgaUdpBus client(Client(emulator));
  ASSERT_EQ(OpenStepped(&client, &emulator), hw::BusStatus::kOk) << client.last_error();
  ASSERT_EQ(client.Preload(2, -12345), hw::BusStatus::kOk);
  ASSERT_EQ(client.Preload(4, 4000), hw::BusStatus::kOk);
  ASSERT_EQ(client.Preload(1, hw::kEncoderMidrange), hw::BusStatus::kOk);  // wraps, as on a board
  EXPECT_EQ(client.Preload(8, 0), hw::BusStatus::kBadChannel);
  EXPECT_EQ(client.Preload(-1, 0), hw::BusStatus::kBadChannel);
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(emulator.ServeOne(1.0));
  EXPECT_EQ(emulator.stats().preloads, 3u);
  hw::EncoderFrame frame;
  ASSERT_EQ(ReadStepped(&client, &emulator, 1e-3, &frame), hw::BusStatus::kOk);
  EXPECT_EQ(frame.counts[2], -12345);
  EXPECT_EQ(frame.counts[4], 4000);
  EXPECT_EQ(frame.counts[1], -hw::kEncoderMidrange);
  EXPECT_EQ(frame.counts[0], 0);

  // A preload while a read is in flight leaves the read alone; the next read shows it.
  ASSERT_EQ(client.BeginRead(2e-3), hw::BusStatus::kOk);
  ASSERT_TRUE(emulator.ServeOne(1.0));
  ASSERT_EQ(client.Preload(3, 77), hw::BusStatus::kOk);
  ASSERT_TRUE(emulator.ServeOne(1.0));
  ASSERT_EQ(client.FinishRead(&frame), hw::BusStatus::kOk);
  EXPECT_EQ(frame.counts[3], 0);
  ASSERT_EQ(ReadStepped(&client, &emulator, 3e-3, &frame), hw::BusStatus::kOk);
  EXPECT_EQ(frame.counts[3], 77);
  EXPECT_EQ(client.health().late + client.health().timeouts, 0u);
}

TEST_F(FpgaEmulatorTest, StaleReplyIsDrainedAndRejectedByLabel) {
  auto bus = Bus();
  double t = 0;
  FpgaEmulator emulator(bus.get(), FpgaEmulatorOptions{}, [&t] { return t; });
  hw::FpgaUdpBus client(Client(emulator));
  ASSERT_EQ(OpenStepped(&client, &emulator), hw::BusStatus::kOk) << client.last_error();
  // The first reply arrives but is never collected; the second request drains it.
  t = 1e-3;
  ASSERT_EQ(client.BeginRead(t), hw::BusStatus::kOk);
  ASSERT_TRUE(emulator.ServeOne(1.0));
  MoveTo(300);
  t = 2e-3;
  ASSERT_EQ(client.BeginRead(t), hw::BusStatus::kOk);
  EXPECT_EQ(client.health().late, 1u);
  EXPECT_EQ(client.health().dropped, 1u);
  ASSERT_TRUE(emulator.ServeOne(1.0));
  hw::EncoderFrame frame;
  ASSERT_EQ(client.FinishRead(&frame), hw::BusStatus::kOk);
  EXPECT_EQ(frame.sequence, 1u);
  EXPECT_NE(frame.counts[0], 0);  // the moved helmet's counts, not the stale reply's zeros
  // Board time since the read before the first frame.
  EXPECT_NEAR(frame.timestamp_s, 1e-3, 1e-7);
  EXPECT_EQ(client.health().frames, 1u);
  EXPECT_EQ(client.FinishRead(&frame), hw::BusStatus::kLinkError);  // nothing in flight
}

// A raw socket speaking the codec, to see what the board answers besides the client's reads.
class RawPort {
 public:
  explicit RawPort(std::uint16_t port) {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_port = htons(port);
    to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ::connect(fd_, reinterpret_cast<const sockaddr*>(&to), sizeof(to));
    timeval wait{.tv_sec = 1, .tv_usec = 0};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &wait, sizeof(wait));
  }
  ~RawPort() { ::close(fd_); }
  void Send(const std::vector<std::uint8_t>& bytes) { ::send(fd_, bytes.data(), bytes.size(), 0); }
  std::vector<std::uint8_t> Receive() {
    std::vector<std::uint8_t> bytes(4096);
    const ssize_t n = ::recv(fd_, bytes.data(), bytes.size(), 0);
    bytes.resize(n > 0 ? static_cast<std::size_t>(n) : 0);
    return bytes;
  }

 private:
  int fd_ = -1;
};

TEST_F(FpgaEmulatorTest, AnswersRegistersAndIgnoresOtherBoardsAndBadRequests) {
  PlaceIndexPulsesOnTheTrajectory();
  auto bus = Bus();
  FpgaEmulatorOptions options;
  options.board_id = 2;
  FpgaEmulator emulator(bus.get(), options);
  RawPort port(emulator.port());
  const hw::RequestTarget board{.node = 2};
  std::vector<std::uint8_t> request;
  const auto read = [&](std::uint32_t address) {
    hw::EncodeQuadletRead(board, 9, address, &request);
    port.Send(request);
    EXPECT_TRUE(emulator.ServeOne(1.0));
    const std::vector<std::uint8_t> reply = port.Receive();
    hw::QuadletReadResponse response;
    EXPECT_EQ(hw::DecodeQuadletReadResponse(
                  reply, {.label = 9, .node = 2, .crc = hw::CrcCheck::kRequireValid}, &response),
              hw::DecodeStatus::kOk);
    return response.data;
  };
  EXPECT_EQ(read(hw::kRegStatus), 0x82000000u);
  EXPECT_EQ(read(hw::kRegEthStatus), 0x40100000u);
  EXPECT_EQ(read(hw::kRegPetExtension), 0x50455401u);
  EXPECT_EQ(read(hw::ChannelRegisterAddress(3, hw::kOffsetEncoderPreload)), 0x800000u);
  hw::EncodeQuadletWrite(board, 10, hw::kRegIpAddress, 0x6400FEA9, &request);
  port.Send(request);
  EXPECT_TRUE(emulator.ServeOne(1.0));
  EXPECT_EQ(read(hw::kRegIpAddress), 0x6600FEA9u);  // Rev 9 adds the board id
  hw::EncodeEncoderPreload(board, 11, 3, -5, &request);
  port.Send(request);
  EXPECT_TRUE(emulator.ServeOne(1.0));
  EXPECT_EQ(read(hw::ChannelRegisterAddress(3, hw::kOffsetEncoderPreload)), 0x800000u - 5);

  // The latch register of a string moved across its first index pulse, and the same quadlet in
  // the real-time block.
  EXPECT_EQ(read(hw::ChannelRegisterAddress(0, hw::kOffsetIndexLatch)), 0u);
  hw::EncodeBlockRead(board, 12, hw::kRtBlockAddress, 272, &request);
  hw::BlockReadResponse response;
  hw::RtBlock block;
  std::vector<std::uint8_t> reply;
  for (int k = 1; k <= 1000; ++k) {
    MoveTo(k);
    port.Send(request);
    EXPECT_TRUE(emulator.ServeOne(1.0));
    reply = port.Receive();
  }
  ASSERT_EQ(hw::DecodeBlockReadResponse(reply, {.label = 12, .node = 2}, 272, &response),
            hw::DecodeStatus::kOk);
  ASSERT_EQ(hw::DecodeRtBlock(response.data, {.index_latch = true}, &block), hw::DecodeStatus::kOk);
  const std::uint32_t latch = read(hw::ChannelRegisterAddress(0, hw::kOffsetIndexLatch));
  EXPECT_GE(hw::IndexLatchPulses(latch), 1);
  EXPECT_EQ(latch, block.encoders[0].index_latch);

  // Another board's request, a request with a bad CRC and garbage get no answer.
  hw::EncodeQuadletRead(hw::RequestTarget{.node = 3}, 1, hw::kRegStatus, &request);
  port.Send(request);
  EXPECT_TRUE(emulator.ServeOne(1.0));
  hw::EncodeQuadletRead(board, 1, hw::kRegStatus, &request);
  request[5] ^= 0x01;
  port.Send(request);
  EXPECT_TRUE(emulator.ServeOne(1.0));
  port.Send({1, 2, 3});
  EXPECT_TRUE(emulator.ServeOne(1.0));
  const FpgaEmulatorStats stats = emulator.stats();
  EXPECT_EQ(stats.other_node, 1u);
  EXPECT_EQ(stats.rejected_requests, 2u);
  EXPECT_EQ(stats.replies, stats.quadlet_reads + stats.block_reads);
  EXPECT_FALSE(emulator.ServeOne(0.01));
}

TEST_F(FpgaEmulatorTest, RefusesBadOptions) {
  auto bus = Bus();
  FpgaEmulatorOptions options;
  options.faults.drop = 0.7;
  options.faults.corrupt = 0.7;
  EXPECT_THROW(FpgaEmulator(bus.get(), options), std::invalid_argument);
  options.faults = {};
  options.faults.delay = -0.1;
  EXPECT_THROW(FpgaEmulator(bus.get(), options), std::invalid_argument);
  options.faults = {};
  options.firmware_version = 6;
  EXPECT_THROW(FpgaEmulator(bus.get(), options), std::invalid_argument);
  EXPECT_THROW(FpgaEmulator(nullptr, FpgaEmulatorOptions{}), std::invalid_argument);
  FpgaEmulator emulator(bus.get(), FpgaEmulatorOptions{});
  EXPECT_THROW(emulator.SetFaults(FpgaFaults{.reorder = 2}), std::invalid_argument);
  // The port is taken.
  FpgaEmulator first(bus.get(), FpgaEmulatorOptions{});
  FpgaEmulatorOptions same;
  same.port = first.port();
  EXPECT_THROW(FpgaEmulator(bus.get(), same), std::runtime_error);
}

}  // namespace
}  // namespace pettwin::sim
