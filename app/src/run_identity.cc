#include "src/run_identity.h"

#include <elf.h>
#include <fmt/format.h>
#include <link.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>

namespace pettwin::app {
namespace {

constexpr std::uint64_t kFnvOffset = 0xcbf29ce484222325ULL;
constexpr std::uint64_t kFnvPrime = 0x100000001b3ULL;

template <typename Bytes>
std::uint64_t Fnv1a(Bytes begin, Bytes end) {
  std::uint64_t hash = kFnvOffset;
  for (auto it = begin; it != end; ++it) {
    hash = (hash ^ static_cast<unsigned char>(*it)) * kFnvPrime;
  }
  return hash;
}

// The GNU build ID of the running executable (the linker's hash of the whole binary, in its
// PT_NOTE segment, already in memory), as hex; empty when it was linked without one.
std::string BuildId() {
  std::string id;
  dl_iterate_phdr(
      [](dl_phdr_info* info, std::size_t, void* data) {
        for (ElfW(Half) i = 0; i < info->dlpi_phnum; ++i) {
          const ElfW(Phdr)& segment = info->dlpi_phdr[i];
          if (segment.p_type != PT_NOTE) continue;
          const char* at = reinterpret_cast<const char*>(info->dlpi_addr + segment.p_vaddr);
          const char* const end = at + segment.p_memsz;
          while (at + sizeof(ElfW(Nhdr)) <= end) {
            const auto* note = reinterpret_cast<const ElfW(Nhdr)*>(at);
            const char* const name = at + sizeof(ElfW(Nhdr));
            const auto* const desc =
                reinterpret_cast<const unsigned char*>(name + ((note->n_namesz + 3) & ~3u));
            if (note->n_type == NT_GNU_BUILD_ID && note->n_namesz == 4 &&
                std::memcmp(name, "GNU", 4) == 0) {
              auto* out = static_cast<std::string*>(data);
              for (ElfW(Word) k = 0; k < note->n_descsz; ++k)
                *out += fmt::format("{:02x}", desc[k]);
              return 1;
            }
            at = reinterpret_cast<const char*>(desc) + ((note->n_descsz + 3) & ~3u);
          }
        }
        return 1;  // the first object is the executable; the libraries are not asked
      },
      &id);
  return id;
}

// The build ID where the linker wrote one: reading the whole executable (hundreds of MB with
// debug information) took a quarter of a paper study's CPU, in every shard and merge. Else
// FNV-1a of its bytes.
std::string BinaryHash() {
  if (std::string id = BuildId(); !id.empty()) return id;
  std::ifstream exe("/proc/self/exe", std::ios::binary);
  if (!exe) throw std::runtime_error("/proc/self/exe: cannot read the running binary to hash it");
  return fmt::format("{:016x}",
                     Fnv1a(std::istreambuf_iterator<char>(exe), std::istreambuf_iterator<char>()));
}

}  // namespace

std::string Fnv1aHex(const std::string& bytes) {
  return fmt::format("{:016x}", Fnv1a(bytes.begin(), bytes.end()));
}

RunIdentity IdentityOf(const std::string& resolved_yaml) {
  static const std::string binary = BinaryHash();
  return {Fnv1aHex(resolved_yaml), binary};
}

void AddIdentityJson(const RunIdentity& identity, nlohmann::ordered_json* json) {
  (*json)["scenario_hash"] = identity.scenario_hash;
  (*json)["binary_hash"] = identity.binary_hash;
}

RunIdentity IdentityFromJson(const nlohmann::ordered_json& json) {
  return {json.value("scenario_hash", std::string()), json.value("binary_hash", std::string())};
}

}  // namespace pettwin::app
