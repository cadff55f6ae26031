// The soak (docs/soak.md): a walk of PETTWIN_SOAK_S seconds (3600 for the hour) through
// `pettwin emulate fpga` and `pettwin emulate ur` on loopback, both injecting faults, recorded
// with --record; then checks that no process's memory grew, that every cycle without a frame is
// one an injected fault spoiled, and that the raw log replays bit for bit. Skipped unless
// PETTWIN_SOAK_S is set: `PETTWIN_SOAK_S=60 ctest --test-dir build/dev -L soak -V`.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "temp_dir.h"

namespace pettwin::testing {
namespace {

const std::string kWalk = std::string(PETTWIN_SCENARIOS_DIR) + "/synthetic_walk.yaml";

// The faults each emulator injects, per reply (FPGA) or per message (UR). A split message must
// be re-framed by the client and costs nothing; each FPGA fault spoils one reply.
const std::vector<std::string> kFpgaFaults = {"--drop",    "0.001", "--truncate", "0.001",
                                              "--corrupt", "0.001", "--delay",    "0.001",
                                              "--reorder", "0.001"};
const std::vector<std::string> kUrFaults = {"--split", "0.05"};

// Memory may settle in the first tenth of the run; after that, RSS may not grow by more than
// this (allocator noise), however long the run.
constexpr long kRssSlackKib = 2048;

// pettwin with `args`, stdout and stderr into `log`.
pid_t Spawn(const std::vector<std::string>& args, const std::filesystem::path& log) {
  std::vector<std::string> strings = {PETTWIN_CLI};
  strings.insert(strings.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& s : strings) argv.push_back(s.data());
  argv.push_back(nullptr);
  const pid_t child = fork();
  if (child == 0) {
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    execv(PETTWIN_CLI, argv.data());
    _exit(127);
  }
  return child;
}

int ExitCode(pid_t child) {
  int status = 0;
  waitpid(child, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

long RssKib(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  }
  return -1;
}

// The first group of `pattern`'s first match in the log, waiting up to 60 s for it to appear.
std::string WaitFor(const std::filesystem::path& log, const std::regex& pattern) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  do {
    const std::string text = std::filesystem::exists(log) ? ReadText(log) : "";
    std::smatch match;
    if (std::regex_search(text, match, pattern)) return match[1];
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  } while (std::chrono::steady_clock::now() < deadline);
  return "";
}

std::uint64_t Count(const std::string& text, const std::string& name) {
  std::smatch match;
  if (!std::regex_search(text, match, std::regex(name + " ([0-9]+)"))) return 0;
  return std::stoull(match[1]);
}

// An emulator in a child process, killed if the test ends before Stop.
class Emulator {
 public:
  Emulator(const std::string& board, const std::vector<std::string>& faults,
           std::filesystem::path log)
      : log_(std::move(log)) {
    std::vector<std::string> args = {"emulate", board, kWalk};
    args.insert(args.end(), faults.begin(), faults.end());
    pid_ = Spawn(args, log_);
    const std::string port = WaitFor(log_, std::regex("listening on 127\\.0\\.0\\.1:([0-9]+)"));
    if (!port.empty()) port_ = std::stoi(port);
  }
  ~Emulator() {
    if (pid_ <= 0) return;
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
  }
  Emulator(const Emulator&) = delete;
  Emulator& operator=(const Emulator&) = delete;

  // SIGTERM, then what it printed at exit.
  std::string Stop() {
    kill(pid_, SIGTERM);
    EXPECT_EQ(ExitCode(pid_), 0) << log_;
    pid_ = -1;
    return ReadText(log_);
  }
  pid_t pid() const { return pid_; }
  int port() const { return port_; }
  const std::filesystem::path& log() const { return log_; }

 private:
  std::filesystem::path log_;
  pid_t pid_ = -1;
  int port_ = 0;
};

struct RssTrace {
  std::vector<long> walk, fpga, ur;  // KiB, one per sample
};

// Samples the three processes' RSS about 100 times over the run, until the walk exits with
// *exit_code (-1: not normally).
RssTrace SampleUntilExit(pid_t walk, const Emulator& fpga, const Emulator& ur, double duration_s,
                         int* exit_code) {
  RssTrace trace;
  const auto period = std::chrono::duration<double>(std::max(0.5, duration_s / 100));
  const auto start = std::chrono::steady_clock::now();
  int status = 0;
  while (waitpid(walk, &status, WNOHANG) == 0) {
    std::this_thread::sleep_for(period);
    const long rss = RssKib(walk);
    if (rss < 0) continue;  // exited meanwhile
    trace.walk.push_back(rss);
    trace.fpga.push_back(RssKib(fpga.pid()));
    trace.ur.push_back(RssKib(ur.pid()));
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("soak: %.0f/%.0f s, RSS KiB walk %ld, fpga emulator %ld, ur emulator %ld\n",
                elapsed, duration_s, rss, trace.fpga.back(), trace.ur.back());
    std::fflush(stdout);
  }
  *exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return trace;
}

// RSS after the first tenth of the run, and the largest after it.
void ExpectNoGrowth(const std::vector<long>& rss, const char* process) {
  ASSERT_GE(rss.size(), 10u) << process;
  const long settled = rss[rss.size() / 10];
  const long peak = *std::max_element(rss.begin() + static_cast<long>(rss.size() / 10), rss.end());
  std::printf("soak: %s RSS KiB first %ld, settled %ld, largest after %ld, last %ld\n", process,
              rss.front(), settled, peak, rss.back());
  EXPECT_LE(peak, settled + kRssSlackKib) << process << " grew";
}

nlohmann::json Summary(const std::filesystem::path& dir) {
  return nlohmann::json::parse(ReadText(dir / "summary.json"));
}

std::vector<std::string> WalkArgs(double duration_s, const std::filesystem::path& out) {
  return {"run",   kWalk,
          "--out", out.string(),
          "--set", "homing=fixture",
          "--set", "safety_action=warn",
          "--set", "duration_s=" + std::to_string(duration_s)};
}

TEST(Soak, WalkThroughBothEmulatorsWithFaultsKeepsMemoryCyclesAndReplay) {
  const char* env = std::getenv("PETTWIN_SOAK_S");
  if (env == nullptr) GTEST_SKIP() << "set PETTWIN_SOAK_S (seconds of walking; 3600: the hour)";
  const double duration_s = std::stod(env);
  ASSERT_GE(duration_s, 10) << "PETTWIN_SOAK_S: at least 10 s, for ten RSS samples to settle";
  const TempDir dir;
  Emulator fpga("fpga", kFpgaFaults, dir.path() / "fpga.log");
  Emulator ur("ur", kUrFaults, dir.path() / "ur.log");
  ASSERT_GT(fpga.port(), 0) << ReadText(fpga.log());
  ASSERT_GT(ur.port(), 0) << ReadText(ur.log());

  std::vector<std::string> args = WalkArgs(duration_s, dir.path() / "walk");
  args.insert(args.end(), {"--backend", "fpga:127.0.0.1:" + std::to_string(fpga.port()), "--robot",
                           "ur:127.0.0.1:" + std::to_string(ur.port()), "--record"});
  const pid_t walk = Spawn(args, dir.path() / "walk.log");
  int walk_exit = -1;
  const RssTrace rss = SampleUntilExit(walk, fpga, ur, duration_s, &walk_exit);
  const std::string fpga_report = fpga.Stop();
  const std::string ur_report = ur.Stop();
  ASSERT_EQ(walk_exit, 0) << ReadText(dir.path() / "walk.log");

  ExpectNoGrowth(rss.walk, "walk");
  ExpectNoGrowth(rss.fpga, "fpga emulator");
  ExpectNoGrowth(rss.ur, "ur emulator");

  const nlohmann::json s = Summary(dir.path() / "walk");
  const nlohmann::json& bus = s["hardware"]["bus"];
  const auto samples = s["samples"].get<std::uint64_t>();
  EXPECT_EQ(s["status"], "complete");
  EXPECT_EQ(samples, static_cast<std::uint64_t>(duration_s * 1000) + 1);
  std::uint64_t injected = 0;
  for (const char* fault : {"dropped", "truncated", "corrupted", "delayed", "reordered"}) {
    injected += Count(fpga_report, fault);
  }
  const auto missed = bus["dropped"].get<std::uint64_t>();
  std::printf(
      "soak: %llu cycles, %llu frames, %llu missed (timeouts %llu, malformed %llu, late %llu); "
      "FPGA faults injected %llu; UR messages split %llu; robot faults %llu\n",
      static_cast<unsigned long long>(samples), bus["frames"].get<unsigned long long>(),
      static_cast<unsigned long long>(missed), bus["timeouts"].get<unsigned long long>(),
      bus["malformed"].get<unsigned long long>(), bus["late"].get<unsigned long long>(),
      static_cast<unsigned long long>(injected),
      static_cast<unsigned long long>(Count(ur_report, "split")),
      s["hardware"]["robot_faults"].get<unsigned long long>());
  // The emulators' own counts (what they served, what they spoiled), to tell a link's fault from
  // the machine's when a check fails.
  std::printf("soak: fpga emulator report:\n%s\nsoak: ur emulator report:\n%s\n",
              fpga_report.c_str(), ur_report.c_str());
  EXPECT_GT(injected, 0u) << fpga_report;
  EXPECT_LE(missed, injected) << "cycles missed beyond the injected faults";
  EXPECT_EQ(s["hardware"]["robot_faults"].get<std::uint64_t>(), 0u);

  args = WalkArgs(duration_s, dir.path() / "replay");
  args.insert(args.end(), {"--backend", "replay:" + (dir.path() / "walk" / "raw.csv").string()});
  const int replay_exit = ExitCode(Spawn(args, dir.path() / "replay.log"));
  ASSERT_EQ(replay_exit, 0) << ReadText(dir.path() / "replay.log");
  const nlohmann::json replay = Summary(dir.path() / "replay")["replay"];
  std::printf("soak: replay %s\n", replay.dump().c_str());
  EXPECT_TRUE(replay["identical"].get<bool>());
  EXPECT_EQ(replay["estimates_compared"].get<std::uint64_t>(), samples);
  EXPECT_EQ(replay["divergences"].get<std::uint64_t>(), 0u);
}

}  // namespace
}  // namespace pettwin::testing
