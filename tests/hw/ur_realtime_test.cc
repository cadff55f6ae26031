#include "pettwin/hw/ur_realtime.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <bit>
#include <charconv>
#include <cmath>
#include <random>

namespace pettwin::hw {
namespace {

// A state whose every field holds a different value.
UrState DistinctState() {
  UrState s;
  s.controller_time_s = 1234.5;
  for (int i = 0; i < 6; ++i) {
    s.q_target[i] = 0.1 * (i + 1);
    s.q_actual[i] = -0.2 * (i + 1) + 1e-17 * i;
    s.qd_actual[i] = 0.01 * (i + 1);
    s.tool_vector_actual[i] = 0.3 + 0.05 * i;
    s.tcp_speed_actual[i] = -0.001 * (i + 1);
  }
  s.robot_mode = 7;
  s.safety_mode = 1;
  s.program_state = 2;
  return s;
}

// Big-endian double at `at`, read independently of the codec.
double DoubleAt(const std::vector<std::uint8_t>& bytes, std::size_t at) {
  std::uint64_t bits = 0;
  for (std::size_t i = 0; i < 8; ++i) bits = bits << 8 | bytes.at(at + i);
  return std::bit_cast<double>(bits);
}

void PutDoubleAt(std::vector<std::uint8_t>* bytes, std::size_t at, double value) {
  const auto bits = std::bit_cast<std::uint64_t>(value);
  for (std::size_t i = 0; i < 8; ++i)
    (*bytes)[at + i] = static_cast<std::uint8_t>(bits >> (56 - 8 * i));
}

void PutSize(std::vector<std::uint8_t>* bytes, std::uint32_t size) {
  for (std::size_t i = 0; i < 4; ++i) (*bytes)[i] = static_cast<std::uint8_t>(size >> (24 - 8 * i));
}

void ExpectSameState(const UrState& a, const UrState& b) {
  EXPECT_EQ(a.controller_time_s, b.controller_time_s);
  EXPECT_EQ(a.q_target, b.q_target);
  EXPECT_EQ(a.q_actual, b.q_actual);
  EXPECT_EQ(a.qd_actual, b.qd_actual);
  EXPECT_EQ(a.tool_vector_actual, b.tool_vector_actual);
  EXPECT_EQ(a.tcp_speed_actual, b.tcp_speed_actual);
  EXPECT_EQ(a.robot_mode, b.robot_mode);
  EXPECT_EQ(a.safety_mode, b.safety_mode);
  EXPECT_EQ(a.program_state, b.program_state);
}

TEST(UrRealtimeCodec, EncodesEveryFieldAtItsOffset) {
  const UrState s = DistinctState();
  const std::vector<std::uint8_t> m = EncodeUrRealtime(s, 1116);
  ASSERT_EQ(m.size(), 1116u);
  EXPECT_EQ(m[0], 0x00);
  EXPECT_EQ(m[1], 0x00);
  EXPECT_EQ(m[2], 0x04);
  EXPECT_EQ(m[3], 0x5C);
  // 1234.5 = 0x40934A0000000000.
  EXPECT_EQ(m[4], 0x40);
  EXPECT_EQ(m[5], 0x93);
  EXPECT_EQ(m[6], 0x4A);
  EXPECT_EQ(m[7], 0x00);
  for (std::size_t i = 0; i < 6; ++i) {
    const int k = static_cast<int>(i);
    EXPECT_EQ(DoubleAt(m, 12 + 8 * i), s.q_target[k]);
    EXPECT_EQ(DoubleAt(m, 252 + 8 * i), s.q_actual[k]);
    EXPECT_EQ(DoubleAt(m, 300 + 8 * i), s.qd_actual[k]);
    EXPECT_EQ(DoubleAt(m, 444 + 8 * i), s.tool_vector_actual[k]);
    EXPECT_EQ(DoubleAt(m, 492 + 8 * i), s.tcp_speed_actual[k]);
  }
  EXPECT_EQ(DoubleAt(m, 756), 7);
  EXPECT_EQ(DoubleAt(m, 812), 1);
  EXPECT_EQ(DoubleAt(m, 1052), 2);
  // Everything else is zero: e.g. qd_target, the gaps and the 3.5+ fields.
  for (const std::size_t at : {60u, 540u, 820u, 1060u, 1108u}) EXPECT_EQ(DoubleAt(m, at), 0) << at;
}

TEST(UrRealtimeCodec, DecodesAHandBuiltMessageByOffset) {
  std::vector<std::uint8_t> m(1060, 0);
  PutSize(&m, 1060);
  PutDoubleAt(&m, 4, 99.25);
  for (std::size_t i = 0; i < 6; ++i) {
    PutDoubleAt(&m, 252 + 8 * i, 0.5 + static_cast<double>(i));
    PutDoubleAt(&m, 444 + 8 * i, -1.0 - static_cast<double>(i));
  }
  PutDoubleAt(&m, 756, 7);
  PutDoubleAt(&m, 812, 3);
  UrState s;
  ASSERT_EQ(DecodeUrRealtime(m, &s), UrDecodeStatus::kOk);
  EXPECT_EQ(s.controller_time_s, 99.25);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(s.q_actual[i], 0.5 + i);
    EXPECT_EQ(s.tool_vector_actual[i], -1.0 - i);
    EXPECT_EQ(s.q_target[i], 0);
  }
  EXPECT_EQ(s.robot_mode, 7);
  EXPECT_EQ(s.safety_mode, 3);
}

TEST(UrRealtimeCodec, RoundTripsEveryAcceptedSize) {
  const UrState s = DistinctState();
  for (std::size_t size = kUrMinMessageBytes; size <= kUrMaxMessageBytes; ++size) {
    const std::vector<std::uint8_t> m = EncodeUrRealtime(s, size);
    ASSERT_EQ(m.size(), size);
    UrState back;
    ASSERT_EQ(DecodeUrRealtime(m, &back), UrDecodeStatus::kOk) << size;
    ExpectSameState(back, s);
  }
  EXPECT_TRUE(EncodeUrRealtime(s, kUrMinMessageBytes - 1).empty());
  EXPECT_TRUE(EncodeUrRealtime(s, kUrMaxMessageBytes + 1).empty());
  std::vector<std::uint8_t> small(1100);
  EXPECT_FALSE(EncodeUrRealtime(s, 1116, small));
}

TEST(UrRealtimeCodec, RefusesShortLongMismatchedAndNonFiniteMessages) {
  const UrState s = DistinctState();
  UrState out;
  out.robot_mode = 42;  // untouched by a refused message
  std::vector<std::uint8_t> m = EncodeUrRealtime(s, 1116);
  EXPECT_EQ(DecodeUrRealtime(std::span(m).first(1059), &out), UrDecodeStatus::kTooShort);
  EXPECT_EQ(DecodeUrRealtime(std::span(m).first(0), &out), UrDecodeStatus::kTooShort);
  EXPECT_EQ(DecodeUrRealtime(std::span(m).first(1060), &out), UrDecodeStatus::kSizeMismatch);
  std::vector<std::uint8_t> long_message(kUrMaxMessageBytes + 1, 0);
  PutSize(&long_message, static_cast<std::uint32_t>(long_message.size()));
  EXPECT_EQ(DecodeUrRealtime(long_message, &out), UrDecodeStatus::kTooLong);
  // The 3.0-3.1 message (1044 bytes) ends before the program state.
  std::vector<std::uint8_t> old(1044, 0);
  PutSize(&old, 1044);
  EXPECT_EQ(DecodeUrRealtime(old, &out), UrDecodeStatus::kTooShort);
  for (const std::size_t at : {4u, 252u, 292u, 444u, 532u, 1052u}) {
    std::vector<std::uint8_t> bad = m;
    PutDoubleAt(&bad, at, std::nan(""));
    EXPECT_EQ(DecodeUrRealtime(bad, &out), UrDecodeStatus::kNotFinite) << at;
    PutDoubleAt(&bad, at, INFINITY);
    EXPECT_EQ(DecodeUrRealtime(bad, &out), UrDecodeStatus::kNotFinite) << at;
  }
  EXPECT_EQ(out.robot_mode, 42);
  EXPECT_EQ(ToString(UrDecodeStatus::kNotFinite), "not_finite");
}

TEST(UrRealtimeCodec, GarbageNeverDecodesUnlessItsSizeFieldIsRight) {
  std::mt19937_64 rng(30003);
  std::uniform_int_distribution<int> byte(0, 255);
  std::uniform_int_distribution<std::size_t> length(0, 1300);
  int decoded = 0;
  for (int n = 0; n < 2000; ++n) {
    std::vector<std::uint8_t> junk(length(rng));
    for (auto& b : junk) b = static_cast<std::uint8_t>(byte(rng));
    if (n % 2 == 0 && junk.size() >= 4) PutSize(&junk, static_cast<std::uint32_t>(junk.size()));
    UrState s;
    const UrDecodeStatus status = DecodeUrRealtime(junk, &s);
    if (status == UrDecodeStatus::kOk) {
      ++decoded;
      EXPECT_GE(junk.size(), kUrMinMessageBytes);
      EXPECT_TRUE(s.q_actual.allFinite());
    }
  }
  EXPECT_GT(decoded, 0);  // some random doubles are all finite
}

std::vector<std::uint8_t> Stream(const std::vector<std::size_t>& sizes) {
  std::vector<std::uint8_t> stream;
  UrState s = DistinctState();
  for (std::size_t k = 0; k < sizes.size(); ++k) {
    s.controller_time_s = static_cast<double>(k);
    const std::vector<std::uint8_t> m = EncodeUrRealtime(s, sizes[k]);
    stream.insert(stream.end(), m.begin(), m.end());
  }
  return stream;
}

// Pops every message; their times in order.
std::vector<double> PopAll(UrStreamFramer* framer) {
  std::vector<double> times;
  std::span<const std::uint8_t> message;
  while (framer->Pop(&message) == UrStreamFramer::Next::kMessage) {
    UrState s;
    EXPECT_EQ(DecodeUrRealtime(message, &s), UrDecodeStatus::kOk);
    times.push_back(s.controller_time_s);
  }
  return times;
}

TEST(UrStreamFramer, ReassemblesByteAtATime) {
  const std::vector<std::uint8_t> stream = Stream({1060, 1116, 1220, 1060});
  UrStreamFramer framer;
  std::vector<double> times;
  for (const std::uint8_t b : stream) {
    framer.Append(std::span(&b, 1));
    const std::vector<double> popped = PopAll(&framer);
    times.insert(times.end(), popped.begin(), popped.end());
  }
  EXPECT_EQ(times, (std::vector<double>{0, 1, 2, 3}));
  EXPECT_EQ(framer.buffered(), 0u);
  EXPECT_FALSE(framer.broken());
}

TEST(UrStreamFramer, TakesManyPerReadAndSplitsAnywhere) {
  std::vector<std::size_t> sizes(50, 1116);
  const std::vector<std::uint8_t> stream = Stream(sizes);
  UrStreamFramer framer;
  framer.Append(stream);
  EXPECT_EQ(PopAll(&framer).size(), 50u);
  // Two reads, cut at every place within the first two messages.
  const std::vector<std::uint8_t> two = Stream({1116, 1060});
  for (std::size_t cut = 0; cut <= two.size(); ++cut) {
    UrStreamFramer f;
    f.Append(std::span(two).first(cut));
    std::vector<double> times = PopAll(&f);
    f.Append(std::span(two).subspan(cut));
    const std::vector<double> rest = PopAll(&f);
    times.insert(times.end(), rest.begin(), rest.end());
    ASSERT_EQ(times, (std::vector<double>{0, 1})) << cut;
  }
  // Received straight into the framer's space, as the client does.
  UrStreamFramer direct;
  const std::span<std::uint8_t> space = direct.Space(stream.size() + 100);
  std::copy(stream.begin(), stream.end(), space.begin());
  direct.Commit(stream.size());
  EXPECT_EQ(PopAll(&direct).size(), 50u);
}

TEST(UrStreamFramer, ABadSizeFieldBreaksTheStreamForGood) {
  for (const std::uint32_t bad : {0u, 8u, 1059u, 4097u, 0xFFFFFFFFu}) {
    std::vector<std::uint8_t> stream = Stream({1060, 1060, 1060});
    std::vector<std::uint8_t> header(4);
    PutSize(&header, bad);
    std::copy(header.begin(), header.end(), stream.begin() + 1060);
    UrStreamFramer framer;
    framer.Append(stream);
    std::span<const std::uint8_t> message;
    EXPECT_EQ(framer.Pop(&message), UrStreamFramer::Next::kMessage);
    EXPECT_EQ(framer.Pop(&message), UrStreamFramer::Next::kBroken) << bad;
    EXPECT_EQ(framer.Pop(&message), UrStreamFramer::Next::kBroken);
    EXPECT_TRUE(framer.broken());
    EXPECT_EQ(framer.bad_size(), bad);
    framer.Reset();
    EXPECT_FALSE(framer.broken());
    EXPECT_EQ(framer.Pop(&message), UrStreamFramer::Next::kNeedMore);
  }
}

TEST(UrScript, ServojPrintsJointsThatRoundTripExactly) {
  UrJoints q;
  q << 0.1, -1.5707963267948966, 2.0 / 3.0, -1e-300, 3.141592653589793, -6.2831853071795862;
  const std::string line = ServojLine(q, 0.008, 0.1, 300);
  EXPECT_EQ(line.rfind("servoj([", 0), 0u) << line;
  EXPECT_EQ(line.back(), '\n');
  EXPECT_NE(line.find("],0,0,0.0080000000000000002,0.10000000000000001,300)"), std::string::npos)
      << line;
  const char* at = line.data() + std::string_view("servoj([").size();
  for (int i = 0; i < 6; ++i) {
    double value = 0;
    const auto [end, error] = std::from_chars(at, line.data() + line.size(), value);
    ASSERT_EQ(error, std::errc());
    EXPECT_EQ(value, q[i]) << i;
    at = end + 1;
  }
  EXPECT_EQ(StopjLine(2), "stopj(2)\n");
}

TEST(UrRealtimeClient, RefusesNonUnicastAddressesBeforeMakingASocket) {
  for (const char* ip : {"0.0.0.0", "255.255.255.255", "224.0.0.1", "239.255.255.250"}) {
    UrClientOptions options;
    options.robot_ip = ip;
    UrRealtimeClient client(options);
    EXPECT_EQ(client.Open(), RobotStatus::kLinkError) << ip;
    EXPECT_NE(client.last_error().find("not a unicast address"), std::string::npos)
        << client.last_error();
    EXPECT_FALSE(client.connected());
    EXPECT_EQ(client.SendScript("stopj(2)"), RobotStatus::kNotOpen);
    EXPECT_EQ(client.health().scripts_sent, 0u);
  }
  UrClientOptions options;
  options.robot_ip = "robot.local";
  UrRealtimeClient client(options);
  EXPECT_EQ(client.Open(), RobotStatus::kLinkError);
  EXPECT_NE(client.last_error().find("not an IPv4 address"), std::string::npos);
}

// An ephemeral port on 127.0.0.1 that nothing listens on (bound, then closed).
std::uint16_t ClosedPort() {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t length = sizeof(address);
  ::bind(s, reinterpret_cast<const sockaddr*>(&address), sizeof(address));
  ::getsockname(s, reinterpret_cast<sockaddr*>(&address), &length);
  ::close(s);
  return ntohs(address.sin_port);
}

TEST(UrRealtimeClient, ReportsARefusedConnectionAndRefusesBadOptions) {
  UrClientOptions options;
  options.robot_ip = "127.0.0.1";
  options.port = ClosedPort();
  UrRealtimeClient client(options);
  EXPECT_EQ(client.Open(), RobotStatus::kLinkError);
  EXPECT_NE(client.last_error().find("refused"), std::string::npos) << client.last_error();
  EXPECT_EQ(client.Poll(), RobotStatus::kNotOpen);
  options.timeout_s = 0;
  UrRealtimeClient bad(options);
  EXPECT_EQ(bad.Open(), RobotStatus::kLinkError);
  EXPECT_NE(bad.last_error().find("out of range"), std::string::npos);
}

TEST(UrRingRobot, RefusesEverythingBeforeOpen) {
  UrRingRobotOptions options;
  options.client.robot_ip = "127.0.0.1";
  UrRingRobot robot(options);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  EXPECT_EQ(robot.Read(0, &X), RobotStatus::kNotOpen);
  EXPECT_EQ(robot.Command(0, X), RobotStatus::kNotOpen);
  robot.Stop(0);
  EXPECT_EQ(robot.commands_sent(), 0u);
  EXPECT_EQ(ToString(RobotStatus::kUnreachable), "unreachable");
  UrGroundTruth truth(options.client);
  EXPECT_FALSE(truth.HelmetPose(0, &X));
}

}  // namespace
}  // namespace pettwin::hw
