#include "pettwin/sim/fpga_emulator.h"

#include <sys/socket.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace pettwin::sim {
namespace {

bool Probability(double p) { return std::isfinite(p) && p >= 0 && p <= 1; }

// The project's extension register as a board with the latch reports it.
constexpr std::uint32_t kExtensionWithLatch =
    hw::kPetExtensionMagic << 8 | hw::kPetCapabilityIndexLatch;

// Velocity is not modelled: every velocity quadlet says "not moving", which hosts accept.
constexpr std::uint32_t kNotMoving = 0x80000000u;

}  // namespace

bool FpgaFaults::Valid(std::string* why) const {
  std::string problem;
  for (const auto& [name, p] :
       {std::pair{"drop", drop}, std::pair{"truncate", truncate}, std::pair{"corrupt", corrupt},
        std::pair{"delay", delay}, std::pair{"reorder", reorder}}) {
    if (problem.empty() && !Probability(p)) {
      problem = std::string(name) + " must be a probability in [0, 1]";
    }
  }
  if (problem.empty() && drop + truncate + corrupt + delay + reorder > 1 + 1e-12) {
    problem = "drop + truncate + corrupt + delay + reorder must not exceed 1";
  }
  if (problem.empty() && !(std::isfinite(delay_ms) && delay_ms >= 0)) {
    problem = "delay_ms must be finite and not negative";
  }
  if (why != nullptr) *why = problem;
  return problem.empty();
}

FpgaEmulator::FpgaEmulator(hw::EncoderBus* bus, FpgaEmulatorOptions options,
                           std::function<double()> clock)
    : bus_(bus),
      options_(options),
      clock_(std::move(clock)),
      start_(Clock::now()),
      rng_(options.faults.seed) {
  std::string why;
  if (bus_ == nullptr) throw std::invalid_argument("FPGA emulator: no encoder bus");
  if (!options_.faults.Valid(&why)) throw std::invalid_argument("FPGA emulator faults: " + why);
  if (options_.board_id > 15) {
    throw std::invalid_argument("FPGA emulator: board id must be 0..15 (STATUS bits 27..24)");
  }
  const hw::BoardIdentity identity =
      hw::DecodeBoardIdentity(options_.hardware_version, options_.firmware_version,
                              options_.eth_status, StatusRegister(), options_.git_desc);
  if (hw::RtBlockLayoutFor(identity, &layout_) != hw::DecodeStatus::kOk) {
    throw std::invalid_argument("FPGA emulator: firmware " +
                                std::to_string(options_.firmware_version) +
                                " has no real-time layout (7 or later)");
  }
  layout_.index_latch = options_.index_latch;
  if (!clock_) {
    clock_ = [start = start_] {
      return std::chrono::duration<double>(Clock::now() - start).count();
    };
  }
  preload_.fill(hw::kEncoderMidrange);

  std::string error;
  socket_ = common::BindLoopback(SOCK_DGRAM, options_.port, &port_, &error);
  if (!socket_.valid()) {
    throw std::runtime_error(
        "FPGA emulator: cannot bind 127.0.0.1:" + std::to_string(options_.port) + ": " + error);
  }
  // Power-up: the counters start at midrange.
  if (bus_->Open() != hw::BusStatus::kOk) {
    throw std::runtime_error("FPGA emulator: the encoder bus did not open");
  }
}

FpgaEmulator::~FpgaEmulator() { Stop(); }

void FpgaEmulator::Start() {
  if (running_) return;
  running_ = true;
  thread_ = std::thread([this] {
    while (WaitAndServe(Clock::time_point::max())) {
    }
  });
}

void FpgaEmulator::Stop() {
  if (!running_) return;
  wake_.Wake();
  thread_.join();
  wake_.Drain();
  running_ = false;
}

bool FpgaEmulator::ServeOne(double timeout_s) {
  if (running_) throw std::logic_error("FpgaEmulator::ServeOne while its thread serves");
  return WaitAndServe(Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                         std::chrono::duration<double>(timeout_s)));
}

void FpgaEmulator::SetFaults(const FpgaFaults& faults) {
  std::string why;
  if (!faults.Valid(&why)) throw std::invalid_argument("FPGA emulator faults: " + why);
  const std::lock_guard lock(stats_mutex_);
  options_.faults = faults;
  rng_.seed(faults.seed);
}

FpgaEmulatorStats FpgaEmulator::stats() const {
  const std::lock_guard lock(stats_mutex_);
  return stats_;
}

std::uint32_t FpgaEmulator::StatusRegister() const {
  return static_cast<std::uint32_t>(layout_.encoder_count) << 28 |
         static_cast<std::uint32_t>(options_.board_id) << 24;
}

bool FpgaEmulator::WaitAndServe(Clock::time_point deadline) {
  while (true) {
    SendDue();
    Clock::time_point until = deadline;
    if (!delayed_.empty()) until = std::min(until, delayed_.front().due);
    const double timeout_s = until == Clock::time_point::max()
                                 ? std::numeric_limits<double>::infinity()
                                 : std::chrono::duration<double>(until - Clock::now()).count();
    std::array<pollfd, 2> fds{pollfd{.fd = socket_.get(), .events = POLLIN, .revents = 0},
                              pollfd{.fd = wake_.read_fd(), .events = POLLIN, .revents = 0}};
    const int ready = common::PollFor(fds, timeout_s);
    if (ready > 0 && (fds[1].revents & POLLIN) != 0) return false;
    if (ready > 0 && (fds[0].revents & POLLIN) != 0) {
      sockaddr_in from{};
      socklen_t length = sizeof(from);
      const ssize_t n = ::recvfrom(socket_.get(), request_.data(), request_.size(), 0,
                                   reinterpret_cast<sockaddr*>(&from), &length);
      if (n >= 0) {
        Handle(std::span<const std::uint8_t>(request_.data(), static_cast<std::size_t>(n)), from);
        return true;
      }
    }
    if (Clock::now() >= deadline) {
      SendDue();
      return false;
    }
  }
}

void FpgaEmulator::Handle(std::span<const std::uint8_t> datagram, const sockaddr_in& from) {
  const std::lock_guard lock(stats_mutex_);
  ++stats_.requests;
  hw::Request request;
  if (hw::DecodeRequest(datagram, options_.request_crc, &request) != hw::DecodeStatus::kOk) {
    ++stats_.rejected_requests;
    return;
  }
  const bool read = request.tcode == hw::TransactionCode::kQuadletRead ||
                    request.tcode == hw::TransactionCode::kBlockRead;
  // Ethernet-only: addressed by board id. Bridge mode: this board is FireWire node 0, and only
  // writes may be broadcast.
  const bool mine = request.no_forward
                        ? request.node == options_.board_id || request.node == hw::kBroadcastNode
                        : request.node == 0 || (request.node == hw::kBroadcastNode && !read);
  if (!mine) {
    ++stats_.other_node;
    return;
  }
  hw::ReplyHeader header;
  header.destination = request.source_id;
  header.label = request.label;
  header.node = request.no_forward ? options_.board_id : 0;
  header.crc = options_.reply_crc;
  header.extra.flags = request.no_forward ? hw::kExtraNoForward : 0;
  header.extra.generation = request.generation;
  std::size_t size = 0;
  switch (request.tcode) {
    case hw::TransactionCode::kQuadletRead:
      ++stats_.quadlet_reads;
      hw::EncodeQuadletReadResponse(header, ReadRegister(request.address), reply_, &size);
      Reply(std::span(reply_).first(size), from);
      return;
    case hw::TransactionCode::kBlockRead: {
      ++stats_.block_reads;
      const auto data = std::span(data_).first(request.data_bytes);
      if ((request.address & 0xFFFF) == hw::kRtBlockAddress) {
        ++stats_.rt_reads;
        if (!RtBlockData(request.data_bytes)) {
          ++stats_.no_sample;
          return;
        }
      } else {
        std::fill(data.begin(), data.end(), std::uint8_t{0});
      }
      hw::EncodeBlockReadResponse(header, data, reply_, &size);
      Reply(std::span(reply_).first(size), from);
      return;
    }
    case hw::TransactionCode::kQuadletWrite:
      ++stats_.writes;
      WriteRegister(request.address, request.value);
      return;
    default:  // block writes: the motor outputs, which a measurement board ignores
      ++stats_.writes;
      return;
  }
}

std::uint32_t FpgaEmulator::ReadRegister(std::uint32_t address) const {
  // The firmware decodes the low 16 bits only.
  const std::uint32_t offset = address & 0xFFFF;
  if (offset == hw::kRegPetExtension) return options_.index_latch ? kExtensionWithLatch : 0;
  if ((offset >> 12) != 0) return 0;  // other address spaces hold nothing here
  const std::uint32_t channel = (offset >> 4) & 0xF;
  const std::uint32_t reg = offset & 0xF;
  if (channel == 0) {
    switch (reg) {
      case hw::kRegStatus:
        return StatusRegister();
      case hw::kRegWatchdog:
        return watchdog_;
      case hw::kRegHardwareVersion:
        return options_.hardware_version;
      case hw::kRegFirmwareVersion:
        return options_.firmware_version;
      case hw::kRegIpAddress:
        return ip_address_;
      case hw::kRegEthStatus:
        return options_.eth_status;
      case hw::kRegGitDesc:
        return options_.git_desc;
      default:
        return 0;
    }
  }
  const std::size_t i = channel - 1;
  if (i >= static_cast<std::size_t>(layout_.encoder_count)) return 0;
  switch (reg) {
    case hw::kOffsetEncoderPreload:
      return preload_[i];
    case hw::kOffsetEncoderPosition:
      return (static_cast<std::uint32_t>(frame_.counts[i]) +
              static_cast<std::uint32_t>(hw::kEncoderMidrange)) &
             hw::kEncoderCounterMask;
    case hw::kOffsetIndexLatch:
      return options_.index_latch && latch_pulses_[i] != 0
                 ? hw::IndexLatchQuadlet(latch_pulses_[i], latch_counts_[i])
                 : 0;
    default:
      return 0;
  }
}

void FpgaEmulator::WriteRegister(std::uint32_t address, std::uint32_t value) {
  const std::uint32_t offset = address & 0xFFFF;
  if ((offset >> 12) != 0) return;
  const std::uint32_t channel = (offset >> 4) & 0xF;
  const std::uint32_t reg = offset & 0xF;
  if (channel == 0) {
    if (reg == hw::kRegWatchdog) watchdog_ = value;
    if (reg == hw::kRegIpAddress) {
      // Rev 9+ adds the board id to the last octet (bits 31..24).
      ip_address_ = options_.firmware_version >= 9
                        ? value + (static_cast<std::uint32_t>(options_.board_id) << 24)
                        : value;
    }
    return;
  }
  const std::size_t i = channel - 1;
  if (reg != hw::kOffsetEncoderPreload || i >= static_cast<std::size_t>(layout_.encoder_count)) {
    return;
  }
  // The firmware keeps bits 23..0 and loads the counter with them.
  preload_[i] = value & hw::kEncoderCounterMask;
  if (bus_->Preload(static_cast<int>(i), hw::SignedPosition(value)) == hw::BusStatus::kOk) {
    ++stats_.preloads;
  }
}

bool FpgaEmulator::RtBlockData(std::size_t data_bytes) {
  const double now_s = clock_();
  const double hz = layout_.clock_hz;
  const auto ticks_at = [hz](double t) {
    return static_cast<std::uint64_t>(std::max(0.0, std::round(t * hz)));
  };
  if (bus_->Read(now_s, &frame_) != hw::BusStatus::kOk) {
    // The board's clock runs on, sample or not.
    board_ticks_ = std::max(board_ticks_, ticks_at(now_s));
    return false;
  }
  hw::RtBlock block;
  // Quadlet 0 holds at least one tick and at most 2^32; what it says is what the board's clock
  // advances by, so the host's sum of them stays within a tick of the frames' timestamps.
  const std::uint64_t ticks = ticks_at(frame_.timestamp_s);
  block.elapsed_ticks = std::clamp<std::uint64_t>(ticks > board_ticks_ ? ticks - board_ticks_ : 0,
                                                  1, std::uint64_t{1} << 32);
  board_ticks_ += block.elapsed_ticks;
  block.status = StatusRegister();
  const bool levels = layout_.revision == hw::RtRevision::kRev8Plus;
  for (std::size_t i = 0; i < static_cast<std::size_t>(layout_.encoder_count); ++i) {
    hw::RtEncoderChannel& channel = block.encoders[i];
    channel.raw = (static_cast<std::uint32_t>(frame_.counts[i]) +
                   static_cast<std::uint32_t>(hw::kEncoderMidrange)) &
                  hw::kEncoderCounterMask;
    if (levels && frame_.index_active[i]) channel.raw |= 1u << 30;
    channel.period = channel.qtr1 = channel.qtr5 = channel.running = kNotMoving;
    // The frame says only where the latest edge latched, so a new edge shows as a new count;
    // the pulse count cycles 1..15 and never returns to 0, so a latch stays visible.
    if (frame_.index_latched[i] &&
        (latch_pulses_[i] == 0 || frame_.index_latch_counts[i] != latch_counts_[i])) {
      latch_pulses_[i] = latch_pulses_[i] % 15 + 1;
      latch_counts_[i] = frame_.index_latch_counts[i];
    }
    if (latch_pulses_[i] != 0) {
      channel.index_latch = hw::IndexLatchQuadlet(latch_pulses_[i], latch_counts_[i]);
    }
  }
  // A read of another length gets that much of the block, zero-padded, as from the firmware's
  // translation table.
  std::size_t size = 0;
  hw::EncodeRtBlock(block, layout_, data_, &size);
  if (data_bytes > size) std::fill(data_.begin() + size, data_.begin() + data_bytes, 0);
  return true;
}

void FpgaEmulator::Reply(std::span<const std::uint8_t> bytes, const sockaddr_in& to) {
  const FpgaFaults& faults = options_.faults;
  ++read_requests_;
  if (faults.stop_after >= 0 && read_requests_ > static_cast<std::uint64_t>(faults.stop_after)) {
    ++stats_.unanswered;
    return;
  }
  double u = std::uniform_real_distribution<double>(0, 1)(rng_);
  const auto pick = [&u](double p) {
    const bool hit = u < p;
    u -= p;
    return hit;
  };
  if (pick(faults.drop)) {
    ++stats_.dropped;
    return;
  }
  if (pick(faults.truncate)) {
    ++stats_.truncated;
    SendNow(bytes.first(std::uniform_int_distribution<std::size_t>(0, bytes.size() - 1)(rng_)), to);
  } else if (pick(faults.corrupt)) {
    ++stats_.corrupted;
    std::vector<std::uint8_t> copy(bytes.begin(), bytes.end());
    const std::size_t packet = copy.size() - hw::kExtraDataBytes;
    const std::size_t at = std::uniform_int_distribution<std::size_t>(0, packet - 1)(rng_);
    copy[at] ^= static_cast<std::uint8_t>(std::uniform_int_distribution<int>(1, 255)(rng_));
    SendNow(copy, to);
  } else if (pick(faults.delay)) {
    ++stats_.delayed;
    const auto delay = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double, std::milli>(faults.delay_ms));
    delayed_.push_back(Pending{Clock::now() + delay, {bytes.begin(), bytes.end()}, to});
    return;
  } else if (pick(faults.reorder) && !held_) {
    ++stats_.reordered;
    held_ = Pending{Clock::now(), {bytes.begin(), bytes.end()}, to};
    return;
  } else {
    SendNow(bytes, to);
  }
  if (held_) {
    SendNow(held_->bytes, held_->to);
    held_.reset();
  }
}

void FpgaEmulator::SendNow(std::span<const std::uint8_t> bytes, const sockaddr_in& to) {
  ::sendto(socket_.get(), bytes.data(), bytes.size(), 0, reinterpret_cast<const sockaddr*>(&to),
           sizeof(to));
  ++stats_.replies;
}

void FpgaEmulator::SendDue() {
  if (delayed_.empty()) return;
  const std::lock_guard lock(stats_mutex_);
  const Clock::time_point now = Clock::now();
  while (!delayed_.empty() && delayed_.front().due <= now) {
    SendNow(delayed_.front().bytes, delayed_.front().to);
    delayed_.pop_front();
  }
}

}  // namespace pettwin::sim
